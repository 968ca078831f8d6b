version: 1
plant:
  no_such_key: 3
