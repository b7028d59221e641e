"""How often the world generator draws again (``sim/generate.py``): seeds 0-499 at 1 to 4
blocks, the draws thrown away before a solvable one.  Writes
docs/generalization/redraws.csv:

    python scripts/world_redraws.py"""

from pathlib import Path

from embedrl.sim.generate import WorldSpec, generate

SEEDS = 500
rows = ["obstacles,seeds,draws,thrown_away,seeds_redrawn,share_thrown_away,most_for_one_seed"]
for obstacles in (1, 2, 3, 4):
    redraws = [generate(WorldSpec(seed=s, obstacles=obstacles)).redraws for s in range(SEEDS)]
    draws = SEEDS + sum(redraws)
    rows.append(f"{obstacles},{SEEDS},{draws},{sum(redraws)},{sum(r > 0 for r in redraws)},"
                f"{sum(redraws) / draws:.4f},{max(redraws)}")
out = Path(__file__).resolve().parents[1] / "docs" / "generalization" / "redraws.csv"
out.write_text("\n".join(rows) + "\n")
print("\n".join(rows))
