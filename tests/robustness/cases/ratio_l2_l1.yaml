# expect: 'l2' | 'l1' | l2/l1 = 100 | range
l1: 0.01
l2: 1.0
m1: 8.0
m2: 8.0
g: 10.0
