# expect: a scene must be a YAML mapping of keys to values, got a list
- name: scene-is-a-list
- domain: {width: 0.1, height: 0.05}
- grid: {dx: 0.0025, m_r: 2.0}
