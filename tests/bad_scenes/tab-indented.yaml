# expect: malformed YAML at line 4, column 1: while scanning for the next token
name: tab-indented
grid:
	dx: 0.0025
	m_r: 2.0
