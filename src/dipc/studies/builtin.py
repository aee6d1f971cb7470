"""The built-in studies: ``dipc study builtin:NAME`` (the same text as examples/studies/NAME.toml).

* ``roa`` — region of attraction of the LQR catch: the largest level of V = eᵀPe that
  simulation confirms, continuous and discrete design, with and without input limits.
* ``gains`` — α, k1 and k3 under the paper's peak inputs as limits: the largest α from which
  every sampled start swings up, and the best gains for it (braking at the speed peak, and
  braking at the edge of the interval as the paper does).
* ``robustness`` — each plant parameter ±50 % in 21 steps (model mismatch), measurement noise,
  delay, input limits, rail length and cart friction, from 37 sampled starts: 10 878 runs,
  one score each.
* ``smoke`` — a 40-run study of a few seconds, to try the machinery.
"""

from __future__ import annotations

ROA = '''\
# Region of attraction of the LQR catch (Sec. V step 1b–c): the largest level c of the LQR
# cost-to-go V(e) = eᵀ·P·e that simulation confirms. Every level tried is checked with states
# sampled ON the boundary eᵀPe = c and INSIDE it, each run with the LQR alone (no supervisor).
# The supervisor catches at V ≤ catch_level (SwingUpConfig, default 1.0) and gives the catch up
# at V > lost_level (default 20): the "stay below 20" variants also require that.
[study]
name = "roa"
kind = "roa"
description = "Largest confirmed level set of V = eᵀPe for the LQR catch"
duration = 4.0        # seconds of LQR per sampled state
seed = 2024

[roa]
samples_on = 1000     # states on eᵀPe = c per level
samples_inside = 200  # states inside it per level
level_min = 0.01
level_max = 100.0
rel_tol = 0.02        # bisection stops when failing/confirmed − 1 ≤ 2 %

[[roa.variant]]
name = "continuous"
lqr_design = "continuous"

[[roa.variant]]
name = "discrete"
lqr_design = "discrete"

[[roa.variant]]
name = "continuous, limited"
lqr_design = "continuous"
u1_max = 22.3         # the paper's peak force [N]
u2_max = 6.35         # the paper's peak torque [N·m]

[[roa.variant]]
name = "discrete, limited"
lqr_design = "discrete"
u1_max = 22.3
u2_max = 6.35

[[roa.variant]]
name = "discrete, stay below 20"
lqr_design = "discrete"
stay_below = 20.0     # = SwingUpConfig.lost_level

[[roa.variant]]
name = "discrete, limited, stay below 20"
lqr_design = "discrete"
u1_max = 22.3
u2_max = 6.35
stay_below = 20.0
'''

GAINS = '''\
# alpha and the gains k1, k3: the largest alpha (half-width of the interval in which link 1 makes
# its rest-to-rest maneuvers) from which every sampled start swings up and balances, with the
# input limits set to the paper's reported peaks (22.3 N, 6.35 N·m). The paper found
# alpha = 0.2 rad the largest "through repeated simulations" (Sec. VI). Two supervisors: the
# default one brakes link 1 when its speed peaks; the paper's brakes only at the edge of the
# interval (brake_at_peak = false).
[study]
name = "gains"
description = "Largest alpha (and best k1, k3) under input limits 22.3 N / 6.35 N·m"
duration = 8.0
seed = 7
chunk_size = 180
metrics = ["success", "times", "peaks", "travel", "maneuvers", "stop_reason"]

[fixed]
u1_max = 22.3
u2_max = 6.35

[starts]              # 16 starts around the paper's (34), Latin hypercube
sampling = "lhs"
n = 16
start_th1 = { offset = [-0.1, 0.1] }
start_th2 = { offset = [-0.5, 0.5] }

[[sweep]]
name = "brake at peak"
alpha = { range = [0.1, 1.5], steps = 15 }
k1 = [0.5, 1.0, 2.0, 4.0]
k3 = [250.0, 500.0, 1000.0]

[[sweep]]
name = "brake at edge"
fixed = { brake_at_peak = false }
alpha = { range = [0.1, 1.5], steps = 15 }
k1 = [0.5, 1.0, 2.0, 4.0]
k3 = [250.0, 500.0, 1000.0]

[summary]
group_by = ["alpha", "k1", "k3"]
maximize = "alpha"
threshold = 1.0       # every start must succeed
heatmaps = [["alpha", "k1"], ["alpha", "k3"]]
'''

ROBUSTNESS = '''\
# Robustness in the manner of the double_pendulum benchmark: one perturbation at a time, each
# in 21 steps, from 37 sampled starts around the paper's (34); score = success rate. Plant
# parameters differ from the controller's model by up to ±50 % (the controller keeps the
# paper's values: model mismatch). Cart friction is the plant's viscous b0 (the model keeps 0).
[study]
name = "robustness"
description = "Success rate under model mismatch, noise, delay, input limits, rail length and cart friction"
duration = 8.0
seed = 11
chunk_size = 250
metrics = ["success", "times", "peaks", "travel", "maneuvers", "stop_reason"]

[starts]
sampling = "lhs"
n = 37
start_th1 = { offset = [-0.05, 0.05] }
start_th2 = { offset = [-0.3, 0.3] }

[[sweep]]
name = "m0"
plant_m0 = { relative = [-0.5, 0.5], steps = 21 }

[[sweep]]
name = "m1"
plant_m1 = { relative = [-0.5, 0.5], steps = 21 }

[[sweep]]
name = "m2"
plant_m2 = { relative = [-0.5, 0.5], steps = 21 }

[[sweep]]
name = "l1"
plant_l1 = { relative = [-0.5, 0.5], steps = 21 }

[[sweep]]
name = "d1"
plant_d1 = { relative = [-0.5, 0.5], steps = 21 }

[[sweep]]
name = "d2"
plant_d2 = { relative = [-0.5, 0.5], steps = 21 }

[[sweep]]
name = "I1"
plant_I1 = { relative = [-0.5, 0.5], steps = 21 }

[[sweep]]
name = "I2"
plant_I2 = { relative = [-0.5, 0.5], steps = 21 }

[[sweep]]
name = "noise"        # σ = level × (1 mm, 10 mm/s, 1 mrad, 10 mrad/s, 1 mrad, 10 mrad/s)
noise_level = { range = [0.0, 5.0], steps = 21 }

[[sweep]]
name = "delay"        # measurement delay in control samples (1 ms each)
delay = { range = [0, 20], steps = 21 }

[[sweep]]
name = "u1_max"
u1_max = { range = [5.0, 100.0], steps = 21, log = true }

[[sweep]]
name = "u2_max"
u2_max = { range = [1.0, 30.0], steps = 21, log = true }

[[sweep]]
name = "rail"         # half-length of the rail [m]: the run stops when |x| exceeds it
rail = { range = [0.01, 0.5], steps = 21, log = true }

[[sweep]]
name = "cart_friction"  # viscous friction of the cart b0 [N·s/m] in the plant, not in the model
cart_friction = { range = [0.0, 10.0], steps = 21 }

[summary]
scores = true
'''

SMOKE = '''\
# A small study to try the machinery: 40 runs of 6 s (long enough for a caught pendulum to
# settle inside the success tolerances: the catches come at 1.4-3 s).
[study]
name = "smoke"
duration = 6.0
seed = 1
chunk_size = 10
metrics = ["success", "times", "peaks", "travel", "stop_reason"]

[[sweep]]
name = "mass"
plant_m2 = { relative = [-0.2, 0.2], steps = 5 }
start_th2 = { offset = [-0.1, 0.1], steps = 4 }

[[sweep]]
name = "alpha"
sampling = "lhs"
n = 20
alpha = { range = [0.1, 0.3] }
'''

BUILTIN: dict[str, str] = {"roa": ROA, "gains": GAINS, "robustness": ROBUSTNESS, "smoke": SMOKE}

DESCRIPTIONS = {
    "roa": "region of attraction of the LQR catch (bisection on V = eᵀPe)",
    "gains": "largest alpha and best k1, k3 under input limits",
    "robustness": "±50 % plant parameters, noise, delay, limits, rail, friction: 10 878 runs",
    "smoke": "40 short runs to try the machinery",
}
