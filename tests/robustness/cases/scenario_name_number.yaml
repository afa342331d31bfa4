# expect: scenario name 7
l1: 0.5
l2: 1.0
m1: 8.0
m2: 8.0
g: 10.0
scenarios:
  7:
    dt: 0.1
