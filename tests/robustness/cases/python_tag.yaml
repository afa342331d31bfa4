# expect: python/object/apply:os.system | line 7
l1: 0.5
l2: 1.0
m1: 8.0
m2: 8.0
g: 10.0
description: !!python/object/apply:os.system ['echo unsafe']
