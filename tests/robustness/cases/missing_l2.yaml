# expect: missing key 'l2'
l1: 0.5
m1: 8.0
m2: 8.0
g: 10.0
