# expect: expected a mapping | list
- 1
- 2
