# expect: YAML syntax error | line
l1: 0.5
l2: [1.0
m1: 8.0
