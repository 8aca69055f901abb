name: wrong_type
plant:
  type: model35
  u_bar: [12.5, um]
controllers:
  - name: nsc
    type: nsc
cases:
  - "500 nm"
