# expect: a scene must be a YAML mapping of keys to values, got a string: 'elastic-wave'
elastic-wave
