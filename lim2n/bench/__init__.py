"""The paper's benchmark: run the tests (:mod:`.runner`), report them (:mod:`.report`,
:mod:`.figures`), and evaluate one policy on random episodes (:mod:`.policy_eval`).

The scenarios and their tests themselves live with the envs (:mod:`lim2n.envs.scenarios`);
speed benchmarks are the scripts in ``benchmarks/``.
"""

from lim2n.bench.policy_eval import evaluate, policy_env_config
from lim2n.bench.report import summarise_runs, write_report
from lim2n.bench.runner import METHODS, SIX_TESTS, EvalConfig, jobs, run_benchmark, told_options

__all__ = [
    "METHODS",
    "SIX_TESTS",
    "EvalConfig",
    "evaluate",
    "jobs",
    "policy_env_config",
    "run_benchmark",
    "summarise_runs",
    "told_options",
    "write_report",
]
