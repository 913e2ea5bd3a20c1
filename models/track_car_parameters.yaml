# Linear single-track model under test in the track-log project (requirements/track_log.yaml).
# The values the data set's authors use for their single-track model (A. Leanza, G. Reina,
# J.-L. Blanco-Claraco, Sensors 21(16):5409, 2021; repository MBDS/sideslip-angle-vehicle-estimation,
# commit 0446c7659152c4064ea6f520369d3c5b56d222df; quoted in data/track_log/PROVENANCE.md).
# Never fitted to the log.  SI units.
m: 982.0          # kg
Iz: 1606.0        # kg m^2; the authors' estimate Jz = m/12 * (1.7^2 + 4.09^2)
lf: 1.33          # m; CoG to front axle
lr: 1.07          # m; CoG to rear axle
cf: 70000.0       # N/rad; front axle cornering stiffness Cf
cr: 120000.0      # N/rad; rear axle cornering stiffness Cr
steering_ratio: 1.0   # the log's delta is the road-wheel angle, mapped to the FMU's swa input
