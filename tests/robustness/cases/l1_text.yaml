# expect: 'l1' | 'long' | must be a number
l1: long
l2: 1.0
m1: 8.0
m2: 8.0
g: 10.0
