# expect: 2: YAML syntax error
,
