# expect: expected a mapping
just a string
