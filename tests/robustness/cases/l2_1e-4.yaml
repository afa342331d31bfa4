# expect: 'l2' | 0.0001 | range
l1: 0.5
l2: 1.0e-4
m1: 8.0
m2: 8.0
g: 10.0
