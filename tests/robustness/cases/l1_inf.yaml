# expect: 'l1' | inf | finite
l1: .inf
l2: 1.0
m1: 8.0
m2: 8.0
g: 10.0
