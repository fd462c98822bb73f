# Issue 17's acceptance study: GamePlan against SUMO's own rules on the real networks that
# ship in SUMO's wheel (scenarios/real/*.yaml: each game's own demand, drt's generated),
# signals kept and removed, 10 seeds a cell, full compliance, 33 % aggressive drivers.
# bs3d and kuehne run with signals removed only (bs3d's game signal never greens half its
# links; kuehne has no unsignalized junction); a10kw's two signals are the game's (phases of
# 10,000 s the player switches: kept, they never change and lock the network under every
# strategy, SUMO's rules included), so its signalized side is SUMO's actuated programs.
#   gameplan-sumo sweep scenarios/sweeps/real-networks.yaml --workers 1 --out docs/results/real-networks
#   gameplan-sumo report docs/results/real-networks
schema_version: 1
name: real-networks
axes:
  signals: [keep, remove]
  strategy: [sumo, gameplan, fifo]
seeds: 10
blocks:
  - {name: kuehne, base: ../real/kuehne.yaml, axes: {signals: [remove]}}
  - {name: bs3d, base: ../real/bs3d.yaml, axes: {signals: [remove]}}
  - {name: fokr_bs, base: ../real/fokr_bs.yaml}
  - {name: fkk_in, base: ../real/fkk_in.yaml}
  - {name: drt, base: ../real/drt.yaml}
  - {name: a10kw, base: ../real/a10kw.yaml, axes: {signals: [actuated, remove]}}
