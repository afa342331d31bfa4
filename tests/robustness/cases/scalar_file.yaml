# expect: expected a mapping | str
just text
