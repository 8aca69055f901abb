name: t
plant: {type: model35}
controllers: [{name: a, type: lq, omega: 300 Hz, zeta: 0.7}]
cases: [1 um, {name: s, step: -2 um}]
