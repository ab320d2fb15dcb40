# paper-5 with vehicle 2 losing V2V for 5 s from t = 1 s, while the platoon still settles
# from the leader's 9 m/s against the followers' 10 m/s: vehicle 2 falls back to ACC on its
# radar, then returns to CACC 2 s after V2V is back. What vehicles 3 and 4 do meanwhile is
# in the report's string-stability ratios, beside the offline simulation's (no fault).
base: paper-5.yaml
name: mid-platoon-fallback
description: paper-5 with vehicle 2's V2V lost for 5 s mid-transient
faults: [{kind: v2v_loss, vehicle: 2, start: 1.0, duration: 5.0}]
