# Linear single-track model under test in the bundled step-steer example.
# Derived (not fitted) from the test vehicle's parameter file: vehiclemodels 3.0.2, parameters/parameters_vehicle1.yaml (Ford Escort)
# and examples/test_vehicle.py.  Written by examples/generate_step_steer.py -- do not edit by hand.
# SI units.  g = 9.81 m/s^2.  L = a + b (LENA + LENB) = 2.39268 m.
m: 1225.888  # kg; m (MASS), total mass = m_s + m_uf + m_ur
Iz: 1538.853  # kg m^2; I_z (IZZ), the only yaw inertia of vehicle_dynamics_mb
lf: 0.91739  # m; CG of the total mass: lf = (m_s*a + m_ur*L)/m, from a (LENA), b (LENB), m_s, m_uf, m_ur
lr: 1.47529  # m; lr = L - lf, so that m*g*lr/L = static front axle load of init_mb
cf: 162536.9  # N/rad; |tire.p_ky1| * Fz_front, Fz_front = m_s*g*b/L + m_uf*g = 7415.0 N (slope B*C*D = Fz*p_ky1 of tire_model.formula_lateral, 2 wheels; = mu*C_Sf*Fz of vehicle_dynamics_st)
cr: 101072.1  # N/rad; |tire.p_ky1| * Fz_rear, Fz_rear = m_s*g*a/L + m_ur*g = 4611.0 N
steering_ratio: 18.0  # -; not in the parameter file: examples/test_vehicle.py STEERING_RATIO (chosen, see docs/example.md)
