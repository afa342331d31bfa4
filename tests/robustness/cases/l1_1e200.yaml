# expect: 'l1' | 1e+200 | range
l1: 1.0e+200
l2: 1.0
m1: 8.0
m2: 8.0
g: 10.0
