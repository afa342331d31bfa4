# expect: expected a mapping | an empty file
