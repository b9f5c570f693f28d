# expect: expected a mapping
- a
- list
