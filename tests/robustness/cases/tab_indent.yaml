# expect: YAML syntax error | line 3
l1: 0.5
	l2: 1.0
