"""IPOPT as the leg solver runs it: every option set explicitly from the scenario's `solver`
block, one solve with its iteration count (which reaches Python only through IPOPT's output
file), and the solver's status by name."""

from __future__ import annotations

import contextlib
import logging
import os
import tempfile

from pydrake.solvers import IpoptSolver, SolverOptions

from mission.interruption import sigterm_kept

ITERATION_LIMIT_HINT = "IPOPT terminated after exceeding the maximum iteration limit"


class _DropIterationLimitHint(logging.Filter):
    """Drake warns at every IPOPT solve that ends on its iteration limit, with generic advice
    about unbounded variables. A leg records IPOPT's status itself (`Max_iteration_exceeded`),
    which every caller reports with the failed leg; a failing replan in closed loop printed one
    such line per attempt, and nothing else. The filter is on the process's "drake" logger, so
    it also quiets the hint for IPOPT programs of a user's own in the same process."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith(ITERATION_LIMIT_HINT)


# pydrake routes Drake's C++ log to Python's logger "drake", in this process and in each worker
logging.getLogger("drake").addFilter(_DropIterationLimitHint())


def make_ipopt() -> IpoptSolver:
    """Drake's IPOPT; raises RuntimeError when this Drake build lacks it (it is required)."""
    ipopt = IpoptSolver()
    if not ipopt.available() or not ipopt.enabled():
        raise RuntimeError("IPOPT is not available in this Drake build; it is required")
    return ipopt


def ipopt_options(ipopt: IpoptSolver, solver) -> SolverOptions:
    """IPOPT's options from a `mission.scenario.types.Solver` block."""
    options = SolverOptions()
    name = ipopt.solver_id()
    options.SetOption(name, "tol", solver.tol)
    options.SetOption(name, "acceptable_tol", solver.acceptable_tol)
    options.SetOption(name, "acceptable_iter", solver.acceptable_iter)
    options.SetOption(name, "max_iter", solver.max_iter)
    options.SetOption(name, "constr_viol_tol", solver.constraint_tol)
    options.SetOption(name, "acceptable_constr_viol_tol", solver.constraint_tol)
    options.SetOption(name, "mu_strategy", solver.mu_strategy)
    options.SetOption(name, "mu_init", solver.mu_init)
    # SPRAL's default "matching" scaling is a matching-based ORDERING that depends on the
    # matrix values, so SPRAL re-ran its symbolic analysis at every iteration (about 40 % of
    # the linear-algebra time). A METIS ordering of the structure is analysed once; unscaled,
    # this well-scaled system factorises as accurately.
    options.SetOption(name, "spral_order", "metis")
    options.SetOption(name, "spral_scaling", "none")
    options.SetOption(name, "spral_nemin", solver.spral_nemin)
    options.SetOption(name, "limited_memory_max_history", solver.limited_memory_max_history)
    options.SetOption(name, "limited_memory_aug_solver", solver.limited_memory_aug_solver)
    options.SetOption(name, "print_level", 0)
    return options


def run_ipopt(ipopt: IpoptSolver, prog, solver):
    """(MathematicalProgramResult, IPOPT iterations) of one solve of `prog` with the options of
    the `solver` block."""
    with _output_file() as log:
        options = ipopt_options(ipopt, solver)
        options.SetOption(ipopt.solver_id(), "output_file", log)
        options.SetOption(ipopt.solver_id(), "file_print_level", 3)
        with sigterm_kept():  # METIS, inside the solve, can take a SIGTERM
            result = ipopt.Solve(prog, None, options)
        return result, _read_iterations(log)


@contextlib.contextmanager
def _output_file():
    """A path for IPOPT's output file that does not outlive the process: on Linux an anonymous
    in-memory file, named through /proc/self/fd (IPOPT opens it by name and truncates it), which
    the kernel frees with the process. A pool worker terminated mid-solve on Ctrl-C left its
    temporary folder in /tmp before. Elsewhere a temporary folder, removed on leaving."""
    if hasattr(os, "memfd_create") and os.path.isdir("/proc/self/fd"):
        descriptor = os.memfd_create("ipopt-output", os.MFD_CLOEXEC)
        try:
            yield f"/proc/self/fd/{descriptor}"
        finally:
            os.close(descriptor)
        return
    with tempfile.TemporaryDirectory(prefix="ipopt-") as folder:
        yield os.path.join(folder, "ipopt.out")


def status_name(result) -> str:
    """IPOPT's status, e.g. "Solve_Succeeded" (Drake's result code where IPOPT gives none)."""
    name = result.get_solver_details().ConvertStatusToString()
    return name.replace(" ", "_") if name else result.get_solution_result().name


def _read_iterations(log: str) -> int:
    """IPOPT's "Number of Iterations" from its output file (0 when it stopped before iterating)."""
    try:
        with open(log) as lines:
            for line in lines:
                if line.startswith("Number of Iterations"):
                    return int(line.split(":")[1])
    except OSError:
        pass
    return 0
