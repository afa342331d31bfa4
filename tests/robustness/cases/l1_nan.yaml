# expect: 'l1' | nan | finite
l1: .nan
l2: 1.0
m1: 8.0
m2: 8.0
g: 10.0
