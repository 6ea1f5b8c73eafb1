# expect: malformed YAML at line 4, column 5: while parsing a flow mapping
name: malformed
domain: {width: 1.0, height: 0.02
grid: {dx: 0.0025, m_r: 2.0}
