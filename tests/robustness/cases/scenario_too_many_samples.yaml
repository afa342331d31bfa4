# expect: 'scenarios.s.dt' | 0.01 | per controller
l1: 0.5
l2: 1.0
m1: 8.0
m2: 8.0
g: 10.0
scenarios:
  s:
    t_final: 1000
    dt: 0.01
