# vehicle parameters, SI
m: 1450.0
Iz: 2600
lf: 1.1
lr: 1.6
