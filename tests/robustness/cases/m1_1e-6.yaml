# expect: 'm1' | 1e-06 | range
l1: 0.5
l2: 1.0
m1: 1.0e-6
m2: 8.0
g: 10.0
