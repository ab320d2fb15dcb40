"""The emulated world, stepped as a pure ``model.World``: the platoon's plant and each
follower's ECUs as a scenario gives them (``build``), the scripted driver (``driver``), the
sensors (``sensing``), each follower's drive-by-wire (``dbw``) and V2V radio (``radio``),
the fault injector (``injector``) on the frames' way out (``outbound``), and what the world
leaves (``trajectory``); the journal that replays a run's world offline (``journal``); the
scripted inputs that drive one daemon without it (``script``).

Event-driven and exact: the plant (``cacc.plant.ExactPlatoon``) is integrated in closed form
from one input change to the next, and the world only acts when something falls due: a
publication slot, a V2V delivery, a drive-by-wire deadline (stale setpoint, end of the
coast), a driver action or a fault's frame.

Publication slots lie on the daemons' tick grid (multiples of Ts, as ``caccd`` arms its
timerfd). Each slot is published ``LEAD`` before its instant and carries the state *at* that
instant, which is already determined then: every input acting before it was commanded more
than D_i earlier. So a daemon's tick samples the plant at the tick instant, as the paper's
zero-order hold assumes and the offline simulator computes. The scenario clock starts on a
slot that is a whole number of every frame's cycle, once every daemon reports STANDBY; until
then the vehicles stand still in their initial state.
"""
