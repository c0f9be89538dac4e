"""`rrg build-model` and `rrg solve` (chapter 2)."""

from __future__ import annotations

from pathlib import Path

import typer

from .output import console, emit_json


def register(app: typer.Typer) -> None:
    @app.command("build-model")
    def build_model_cmd(config: Path = typer.Option(..., "--config", help="configs/finite/*.yaml"),
                        seed: int = typer.Option(0, "--seed", min=0),
                        graph: Path = typer.Option(None, "--graph", help="write the policy graph (DOT; PNG too if Graphviz is installed)"),
                        graph_min_prob: float = typer.Option(0.01, "--graph-min-prob", help="drop branches below this probability"),
                        json: bool = typer.Option(False, "--json")) -> None:
        """Planar abstraction (§2.2) + stochastic model (§2.3.2) + HSVI, cached."""
        from ..finite.config import load_finite_config

        load_finite_config(config)  # a bad config is reported before the slow imports below
        from ..finite.pipeline import build_model, write_policy_graph

        out = build_model(config, seed)
        if graph is not None:
            g = write_policy_graph(config, graph, seed, graph_min_prob)
            console.print(f"policy graph: {g['nodes']} nodes, {g['edges']} arcs -> {g['dot']}"
                          + (f" and {g['png']}" if g["png"] else " (no Graphviz 'dot': PNG skipped)"))
        # stopped_on_time: HSVI ran out of time before ε, so the policy depends on the machine's load
        keys = ["abstract_states", "actions", "observations", "alpha_vectors", "lower", "upper",
                "hsvi_seconds", "stopped_on_time", "artifact"]
        if json:
            emit_json({k: out[k] for k in keys})
        else:
            if out["cached"]:
                console.print(f"up to date: {out['artifact']} (no work done)")
            for k in keys + ["open_gripper_states", "clusters"]:
                console.print(f"{k}: {out[k]}")

    @app.command("solve")
    def solve_cmd(file: Path = typer.Argument(..., help="a Cassandra .pomdp file"),
                  timeout: float = typer.Option(10.0, "--timeout", min=0.001,
                                                help="seconds the solve may take (initial bounds included, parsing not)"),
                  epsilon: float = typer.Option(1e-3, "--epsilon", min=0.0),
                  max_memory: float = typer.Option(2.0, "--max-memory", min=0.001,
                                                   help="GB the sparse model and the solver's working set may take"),
                  seed: int = typer.Option(0, "--seed", min=0,
                                           help="seeds the observations HSVI's trials follow and the simulations"),
                  threads: int = typer.Option(None, "--threads", min=1,
                                              help="threads to use (default: the cores other processes leave free)"),
                  policy_out: Path = typer.Option(None, "--policy-out",
                                                  help="write the alpha vectors: FILE.policy (SARSOP XML) or FILE.h5"),
                  simulate_runs: int = typer.Option(0, "--simulate", min=0,
                                                    help="simulate the policy N times and report its mean discounted reward"),
                  json: bool = typer.Option(False, "--json")) -> None:
        """Solve any .pomdp file with HSVI."""
        from ..finite.pomdp_format import read_pomdp, require_discounted

        if policy_out is not None:
            from ..finite.hsvi.policy import check_policy_path

            check_policy_path(policy_out)
        m = read_pomdp(file, max_bytes=int(max_memory * 1e9))
        require_discounted(m, str(file))
        # compiled kernels: after the file is known to be good
        from ..finite.hsvi import HSVISolver, simulate, solve_info, write_policy

        policy, r = solve_info(HSVISolver(epsilon=epsilon, timeout=timeout, seed=seed, threads=threads,
                                          max_memory=0.5 * max_memory * 1e9), m)
        S, A, Z = m.shape
        out = {"states": S, "actions": A, "observations": Z, "lower": r.lower, "upper": r.upper,
               "seconds": r.seconds, "alpha_vectors": int(len(policy.vectors)), "seed": seed,
               "cpu_seconds": r.cpu_seconds, "threads": r.threads, "converged": r.converged}
        if policy_out is not None:
            out["policy_out"] = str(write_policy(policy, policy_out, Path(file).name))
        if simulate_runs:
            out["simulation"] = simulate(policy, m, simulate_runs, seed)
        if json:
            emit_json(out)
        else:
            for k, v in out.items():
                console.print(f"{k}: {v}")
