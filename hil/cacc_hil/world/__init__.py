"""The emulated world: the platoon's plant, the leader, the driver, the sensors, each
follower's drive-by-wire (``dbw``) and V2V radio (``radio``) and the fault injector
(``injector``), stepped as a pure ``model.World``; the journal that replays a run's world
offline (``journal``); the scripted inputs that drive one daemon without it (``script``)."""
