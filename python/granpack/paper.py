"""Hakuno & Hirao (1973): the parameters and numbers the reproduction compares with
(transcribed from the paper; see shared/paper-data.toml in the project's sources)."""

# Fig. 9: the seven packings (100 disks, box width 1, Gs 1). Where the paper is unclear, our
# choices: (b) friction, (c) cohesion; (e) and (f) use type M.
FIG9 = {
    "a": dict(title="one size (S), no friction, no cohesion", gradation="S", r_max=0.04, theta=0.0, cohesion=0.0),
    "b": dict(title="one size (S), friction theta = 0.4", gradation="S", r_max=0.04, theta=0.4, cohesion=0.0),
    "c": dict(title="one size (S), cohesion C = 0.003", gradation="S", r_max=0.04, theta=0.0, cohesion=0.003),
    "d": dict(title="large, medium and small sizes (M), no friction", gradation="M", r_max=0.15, theta=0.0, cohesion=0.0),
    "e": dict(title="friction only (M, theta = 0.4)", gradation="M", r_max=0.15, theta=0.4, cohesion=0.0),
    "f": dict(title="cohesion only (M, C = 0.003)", gradation="M", r_max=0.15, theta=0.0, cohesion=0.003),
    "g": dict(title="sizes uniformly distributed (G), no friction", gradation="G", r_max=0.08, theta=0.0, cohesion=0.0),
}
N_PARTICLES = 100

# Table 1: void ratio of mixtures of diameters 0.04 / 0.08 / 0.16 by number ratio (percent).
TABLE1_DIAMETERS = (0.04, 0.08, 0.16)
TABLE1 = [
    {"ratio": (0, 100, 0), "e": {0.0: 0.27, 0.4: 0.47}},
    {"ratio": (40, 40, 20), "e": {0.0: 0.31, 0.4: 0.36}},
    {"ratio": (20, 30, 50), "e": {0.0: 0.27}},
    {"ratio": (10, 20, 70), "e": {0.0: 0.27}},
]
OTHERS = {"Murayama, 4 sizes": 0.28, "Satake, 2 sizes": 0.22}
