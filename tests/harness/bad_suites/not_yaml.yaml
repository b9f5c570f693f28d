# expect: not valid YAML
name: [unclosed
seed: {
