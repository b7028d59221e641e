"""A folder's report, as ``python -m embedrl.report`` writes it (``__main__.py`` says what
goes where and checks the options)."""

from __future__ import annotations

import argparse
import re
import shutil
from pathlib import Path

import numpy as np
import torch

from embedrl.config import UserError
from embedrl.evolution.rebuild import best_genomes, condition_of
from embedrl.report import distributions, findings
from embedrl.report.curves import arena_figure
from embedrl.report.draw import save
from embedrl.report.embedding_plot import embedding_pictures
from embedrl.report.lead import lead_rows
from embedrl.report.lead import to_csv as lead_csv
from embedrl.report.run_plots import best_policy_figure
from embedrl.report.select import cut, only
from embedrl.report.summary import summary_rows, to_csv, to_markdown
from embedrl.runs import expected_jobs, find_jobs


def write_report(args: argparse.Namespace) -> None:
    """The report of ``args.folders`` (``__main__.main``'s options, checked) into ``--out``."""
    folder = args.folders[0]
    out = args.out or folder / "report"
    jobs = only(find_jobs_of(args.folders, out), args.methods, args.arenas)
    if not jobs:
        raise UserError(f"no experiment found under {' '.join(map(str, args.folders))} "
                        "(looked for config.yaml written by python -m embedrl)")
    cut_short = args.evals is not None
    done = [j for j in jobs if j.metrics]
    if cut_short:
        done = [cut(j, args.evals) for j in done]
    against = findings.against(done, args.against, args.expect) if args.against else []
    if args.against and not against:
        labels = sorted({j.label for j in done})
        raise UserError(f"--against {args.against!r}: no such condition, or none beside it "
                        f"in its arena; the conditions are {', '.join(labels)}")
    out.mkdir(parents=True, exist_ok=True)
    _clear_earlier_pictures(out, embeddings=not (args.no_embeddings or cut_short))
    rows = summary_rows(done)
    (out / "summary.csv").write_text(to_csv(rows))
    table = to_markdown(rows)
    (out / "summary.md").write_text(table)

    title = ', '.join(map(str, args.folders))
    lines = [f"# embedrl report: {title}"
             + (f", cut at {args.evals} evaluations" if cut_short else ""), ""]
    for arena in sorted({j.arena for j in done}):
        name = f"curves_{arena}.png"
        save(arena_figure(arena, done), out / name)
        lines += [f"## {arena}", "", f"![{arena}]({name})", ""]
    lines += ["## Summary", "", table]
    contrasts = findings.contrast_rows(done)
    (out / "contrasts.csv").unlink(missing_ok=True)     # an earlier report's, of other jobs
    if contrasts:
        (out / "contrasts.csv").write_text(findings.to_csv(contrasts))
        lines += ["## The paper's findings as contrasts", "", findings.to_markdown(contrasts)]
        lines += _distribution_pictures(done, out)

    (out / "against.csv").unlink(missing_ok=True)
    (out / "lead.csv").unlink(missing_ok=True)
    if against:
        lead = lead_rows(done) if args.against == "raw" else []
        # one family a page: the lead's changes beside the contrasts' tests
        against = findings.contrast_rows(
            done, against, also=((lead, {"p_change": "p_change_holm"}),) if lead else ())
        (out / "against.csv").write_text(findings.to_csv(against))
        lines += [f"## Every condition against {args.against}", "",
                  findings.to_markdown(against)]
        if lead:
            (out / "lead.csv").write_text(lead_csv(lead))
            lines += ["The lead over the raw readings against the sonars: `lead.csv` "
                      "(`report/lead.py`), its changes' p-values adjusted by Holm with "
                      "`against.csv`'s tests as one family.", ""]

    def wanted(arena: str, method: str) -> bool:     # the jobs --methods and --arenas keep
        return all(given is None or value in given.split(",")
                   for given, value in ((args.methods, method), (args.arenas, arena)))
    problems = [p for f in args.folders
                for p in _problems(f, [j for j in jobs if f in (j.path, *j.path.parents)],
                                   wanted, {(j.arena, j.method) for j in jobs})]
    if problems:
        lines += ["## Not finished", ""] + [f"- {p}" for p in problems] + [""]

    traj = out / "trajectories"
    shown = []
    for j in [] if cut_short else done:
        src = j.path / "trajectories.png"
        dst = traj / (re.sub(r"[^\w.=-]+", "_", f"{j.arena}_{j.label}").strip("_") + ".png")
        traj.mkdir(exist_ok=True)
        if src.is_file():
            shutil.copyfile(src, dst)
        elif not _draw_best_policy(j, dst):     # a committed round keeps no pictures
            continue
        shown.append(f"![{j.arena} {j.label}](trajectories/{dst.name})")
    if shown:
        lines += ["## Best policies", ""] + shown + [""]
    if not cut_short:      # --no-embeddings: those an earlier report drew are kept, and shown
        pictures = (sorted((out / "embeddings").glob("*.png")) if args.no_embeddings
                    else embedding_pictures(done, out / "embeddings"))
        if pictures:
            lines += ["## Embeddings", ""] + [f"![{p.stem}](embeddings/{p.name})"
                                               for p in pictures] + [""]
    (out / "report.md").write_text("\n".join(lines))
    print(table, end="")
    for p in problems:
        print(f"not finished: {p}")
    print(f"wrote {out}/report.md, summary.csv, {len({j.arena for j in done})} curve figures")


def _clear_earlier_pictures(out: Path, embeddings: bool) -> None:
    """A report written again into its folder must not keep the pictures of jobs that are
    gone: remove the PNGs an earlier report wrote there, and nothing else."""
    stale = [*out.glob("curves_*.png"), *out.glob("km_*.png"), *out.glob("profiles_*.png"),
             *(out / "trajectories").glob("*.png")]
    if embeddings:
        stale += (out / "embeddings").glob("*.png")
    for picture in stale:
        picture.unlink()


def find_jobs_of(folders: list[Path], out: Path):
    """Every job of ``folders`` but those of the report's own folder."""
    return [j for f in folders for j in find_jobs(f) if out not in j.path.parents]


def _distribution_pictures(jobs, out: Path) -> list[str]:
    """Kaplan-Meier curves and performance profiles of each arena's findings' sets."""
    lines = []
    for arena in sorted({j.arena for j in jobs}):
        pools = distributions.arena_pools(jobs, arena)
        if not pools:
            continue
        save(distributions.km_figure(arena, pools), out / f"km_{arena}.png")
        save(distributions.profile_figure(arena, pools), out / f"profiles_{arena}.png")
        lines += [f"![{arena} time to 5 of 5](km_{arena}.png)",
                  f"![{arena} performance profiles](profiles_{arena}.png)", ""]
    return ["## The findings' sets: time to 5 of 5, and final fitness", "", *lines] if lines else []


def _problems(folder: Path, jobs, wanted, found: set) -> list[str]:
    """What is not finished in ``folder`` (its ``jobs``), and what its sweep record asks
    for that no folder of the report holds (``found``) among the jobs ``wanted``."""
    out = [f"{j.arena} {j.label}: {j.status} ({j.note})" for j in jobs
           if j.status != "finished"]
    expected = expected_jobs(folder)
    if expected:
        out += [f"{a} {m}: missing (no folder yet)" for a, m in expected
                if (a, m) not in found and wanted(a, m)]
    return out


def _draw_best_policy(job, path: Path) -> bool:
    """The best run's five paths, from best_genomes.csv and config.yaml alone."""
    if not (job.path / "best_genomes.csv").is_file():
        return False
    try:
        condition = condition_of(job.path)
    except UserError:
        return False
    fitness, genomes = best_genomes(job.path)
    run = int(np.argmax(fitness))
    genome = torch.as_tensor(genomes[run:run + 1], dtype=torch.float32)
    title = f"{job.method} in '{job.arena}'"
    worlds = condition.arenas(1)
    if len(worlds) > 1 or worlds[0] is not condition.arena:
        # trained on worlds drawn each generation: the best genome earned its fitness in
        # the worlds of the generation that found it; draw it in the first of them
        cols = job.metrics[run]
        found = int(cols["generation"][np.argmax(cols["best_so_far"] >= fitness[run] - 1e-9)])
        condition = condition.with_arena(condition.arenas(found)[0])
        title = f"{job.method} in world 1 of {len(worlds)} of generation {found}"
    ev = condition.evaluate(genome, record=True)
    save(best_policy_figure(ev, condition.arena, condition.physics, condition.policy, genome,
                            title, run), path)
    return True
