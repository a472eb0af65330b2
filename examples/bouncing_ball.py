"""A complete new model in locomotor: a ball bouncing with restitution e."""
import locomotor as lm


def fall(t, x, p, dx):                 # flow: x = (height, velocity)
    dx[0] = x[1]
    dx[1] = -p.g                       # parameters by name


def height(x, x_entry, tau, p):        # threshold: impact when height = 0
    return x[0]


def bounce(x, p, x_new):               # transition map: v -> -e v
    x_new[0] = 0.0
    x_new[1] = -p.e * x[1]


def lift(z, p, s, x):                  # section: z = (speed just after impact)
    x[0] = 0.0
    x[1] = z[0]


def reduce(x, p, s, z):
    z[0] = x[1]


ball = lm.Model(
    name="bouncing-ball",
    params=(lm.Param("e", 0.8, "", 0.0, 1.0, closed="both", doc="restitution"),
            lm.Param("g", 9.81, "m/s^2", 0.0, doc="gravity")),
    modes=(lm.Mode("air", ("y", "v"), fall,
                   events=(lm.Event("impact", height, -1, target="air", reset=bounce),)),),
    sections=(lm.Section("impact", "air", "impact", ("v",), lift, reduce),),
    initial_mode="air",
    x0={"y": 1.0, "v": 0.0},
)

if __name__ == "__main__":
    traj = lm.simulate(ball, t_end=10.0)
    print(traj.outcome, f"after {len(traj.events)} bounces, t = {traj.t_final:.6f}")
    rmap = lm.ReturnMap(ball)
    print("speed after the next impact:", rmap([3.0]), "; derivative:", lm.jacobian_fd(rmap, [3.0])[0])
