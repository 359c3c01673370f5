// insmc gate: the statistical regression gates of a gates file (study/gate.hpp); exit 3 when any fails.
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "app/commands.hpp"
#include "study/gate.hpp"

namespace app {

using namespace study;

CommandAction addGateCommand(CLI::App& root) {
  struct Options {
    std::string file;
    GateOptions g;
    std::optional<std::string> out;
  };
  auto o = std::make_shared<Options>();
  CLI::App* gc = root.add_subcommand("gate", "Run the regression gates of a gates file (scenarios/gates/*.yaml): prints "
                                             "every check, writes gate.json, exits 3 if any check fails");
  gc->add_option("gates", o->file, "Gates YAML file")->required()->check(CLI::ExistingFile);
  gc->add_option("--threads", o->g.threads, "OpenMP threads [count]; results do not depend on it")
      ->default_val(1)
      ->check(CLI::PositiveNumber);
  gc->add_option("--out", o->out, "Output directory for gate.json (default: results/gates/<name>/)");
  gc->add_flag("--update-baseline", o->g.update_baseline,
               "Rewrite the baseline files from this run (only for checks whose other assertions pass; see README)");
  // TEST ONLY: hidden (empty group). Multiplies the filter's velocity/attitude process noise so the
  // tests can show the gates catch a fault; never use it for a real run.
  gc->add_option("--test-fault-q-scale", o->g.fault_q_scale, "TEST ONLY fault injection")->group("")->check(CLI::PositiveNumber);
  return [gc, o]() -> int {
    if (!*gc) return -1;
    const GateSpec spec = loadGates(o->file);
    const std::filesystem::path dir = o->out ? std::filesystem::path(*o->out) : std::filesystem::path("results") / "gates" / spec.name;
    const GateOutput out = runGates(spec, o->g, dir);
    std::cout << out.table;
    for (const auto& f : out.baselines_written) std::cout << "baseline written: " << f.string() << "\n";
    return out.passed ? 0 : 3;
  };
}

}  // namespace app
