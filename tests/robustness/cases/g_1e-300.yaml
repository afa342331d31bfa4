# expect: 'g' | 1e-300 | range
l1: 0.5
l2: 1.0
m1: 8.0
m2: 8.0
g: 1.0e-300
