# expect: 'g' | True | must be a number
l1: 0.5
l2: 1.0
m1: 8.0
m2: 8.0
g: true
