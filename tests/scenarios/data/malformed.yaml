name: malformed
plant:
  type: model35
controllers: [ {name: nsc, type: nsc}
cases:
  - "500 nm"
