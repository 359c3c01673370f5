# expect: 6: YAML syntax error: illegal map value
# A key indented under a scalar value: not YAML.
segments:
  - wait: {duration_s: 10}
trials: 3
  seed: 4
