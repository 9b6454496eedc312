"""The C library's safety: NULL pointers and the stop flag, in a small C program.

- every public function refuses a NULL pointer it needs with ``PPSFDA_CALL_NULL``,
  dereferences nothing and writes nothing (ppsfda.h says which may be NULL);
- ``ppsfda_solve_inputs`` stops at the next block of ``PPSFDA_STOP_ROWS`` rows once its
  stop flag is raised (before the call, or by another thread during it), says so with
  ``PPSFDA_CALL_STOPPED`` and reports the rows done; the rows after them are not written.

Each check prints ``name ok`` or ``name FAIL ...``; the program is compiled once with
``gcc -std=c99 -Wall -Wextra -Werror -pedantic`` and the tests read its lines.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LIBRARY = ROOT / "src" / "libppsfda"
GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc is not installed")

PROGRAM = r"""
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ppsfda.h"

#define SENTINEL (-7)

static int check(const char *name, int ok, const char *detail)
{
    printf("%s %s %s\n", name, ok ? "ok" : "FAIL", ok ? "" : detail);
    return ok;
}

/* Example 1 (tests/c/test_c_library.py): l actuated, P_i = A_i + l_i w_i, u_i = z_i */
static const ppsfda_design EXAMPLE1 = {
    {{2, 2, 1}, {11, 7, 1}, {2, 12, 2}},
    {{0.65310080024337258, -0.10468722541930819, -0.74999995303698075},
     {0.3123242681566375, -0.41841218618752524, -0.85286856781698595},
     {0.56759428169726833, -0.33961270915101871, 0.74999995944511089}},
    {{0.66341412462368177, 0.55667010457160226, 0.50000009392602651},
     {0.92541669518213476, 0.33682388905545002, 0.17364794280306861},
     {0.15038002439457437, -0.8528691383520165, -0.50000008110976979}},
    {10, 10, 10},
    0,
    0,
};

static void null_checks(void)
{
    const double P[3][3] = {{0}}, u[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, d[3] = {1, 1, 1};
    ppsfda_row_result r;
    r.status = SENTINEL;
    check("row_null_P", ppsfda_solve_row(NULL, u, d, 0, &r) == PPSFDA_CALL_NULL && r.status == SENTINEL, "");
    check("row_null_u", ppsfda_solve_row(P, NULL, d, 0, &r) == PPSFDA_CALL_NULL && r.status == SENTINEL, "");
    check("row_null_d", ppsfda_solve_row(P, u, NULL, 0, &r) == PPSFDA_CALL_NULL && r.status == SENTINEL, "");
    check("row_null_out", ppsfda_solve_row(P, u, d, 0, NULL) == PPSFDA_CALL_NULL, "");

    double flat_u[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, flat_P[9] = {0}, roots[16], travels[24], res[8], raw[8];
    signed char real[8], path[1];
    int status[1] = {SENTINEL};
    void *args[10] = {flat_P, flat_u, (void *)d, roots, real, travels, res, raw, status, path};
    int all = 1;
    for (int k = 0; k < 10; ++k) {
        void *a[10];
        memcpy(a, args, sizeof a);
        a[k] = NULL;
        int got = ppsfda_solve_rows(1, a[0], a[1], a[2], 0, a[3], a[4], a[5], a[6], a[7], a[8], a[9]);
        all &= got == PPSFDA_CALL_NULL && status[0] == SENTINEL;
    }
    check("rows_null_each", all, "a NULL pointer of ppsfda_solve_rows was not refused");
    check("rows_none_null_ok",
          ppsfda_solve_rows(0, NULL, NULL, NULL, 0, NULL, NULL, NULL, NULL, NULL, NULL, NULL) == PPSFDA_CALL_DONE,
          "zero rows need no pointer");

    double inputs[3] = {5, 5, 5};
    int st[1] = {SENTINEL};
    ppsfda_batch out = {0};
    out.status = st;
    size_t done = 99;
    int got = ppsfda_solve_inputs(NULL, inputs, 0, 1, &out, NULL, &done);
    check("inputs_null_design", got == PPSFDA_CALL_NULL && done == 0 && st[0] == SENTINEL, "");
    done = 99;
    got = ppsfda_solve_inputs(&EXAMPLE1, NULL, 0, 1, &out, NULL, &done);
    check("inputs_null_inputs", got == PPSFDA_CALL_NULL && done == 0 && st[0] == SENTINEL, "");
    got = ppsfda_solve_inputs(&EXAMPLE1, inputs, 0, 1, NULL, NULL, &done);
    check("inputs_null_out", got == PPSFDA_CALL_NULL && done == 0, "");
    got = ppsfda_solve_inputs(&EXAMPLE1, inputs, 0, 1, &out, NULL, NULL);
    check("inputs_optional_null", got == PPSFDA_CALL_DONE && st[0] == PPSFDA_ROW_OK, "stop, done and fields may be NULL");
}

/* n rows of Example 1 inputs around l = (5, 5, 5), statuses preset to SENTINEL */
static double *rows_of_inputs(size_t n, int **status)
{
    double *x = malloc(3 * n * sizeof *x);
    *status = malloc(n * sizeof **status);
    for (size_t r = 0; r < n; ++r) {
        for (int i = 0; i < 3; ++i) x[3 * r + i] = 5.0 + 0.001 * (double)((r * (i + 1)) % 997);
        (*status)[r] = SENTINEL;
    }
    return x;
}

static size_t written(const int *status, size_t n)
{
    size_t k = 0;
    for (size_t r = 0; r < n; ++r) k += status[r] != SENTINEL;
    return k;
}

static volatile int raised;

static void *raise_soon(void *arg)
{
    (void)arg;
    struct timespec pause = {0, 20 * 1000000L};
    nanosleep(&pause, NULL);
    raised = 1;
    return NULL;
}

static void stop_checks(void)
{
    char detail[160];
    size_t n = 2 * PPSFDA_STOP_ROWS + 5, done = 99;
    int *status;
    double *x = rows_of_inputs(n, &status);
    ppsfda_batch out = {0};
    out.status = status;

    volatile int stop = 1;
    int got = ppsfda_solve_inputs(&EXAMPLE1, x, 0, n, &out, &stop, &done);
    snprintf(detail, sizeof detail, "returned %d, done %zu, %zu rows written", got, done, written(status, n));
    check("stop_raised_before", got == PPSFDA_CALL_STOPPED && done == 0 && written(status, n) == 0, detail);

    stop = 0;
    got = ppsfda_solve_inputs(&EXAMPLE1, x, 0, n, &out, &stop, &done);
    snprintf(detail, sizeof detail, "returned %d, done %zu, %zu rows written", got, done, written(status, n));
    check("stop_never_raised", got == PPSFDA_CALL_DONE && done == n && written(status, n) == n, detail);
    free(x);
    free(status);

    /* raised by another thread 20 ms into a call that would take seconds */
    n = 2000000;
    x = rows_of_inputs(n, &status);
    out.status = status;
    pthread_t id;
    raised = 0;
    pthread_create(&id, NULL, raise_soon, NULL);
    got = ppsfda_solve_inputs(&EXAMPLE1, x, 0, n, &out, &raised, &done);
    pthread_join(id, NULL);
    snprintf(detail, sizeof detail, "returned %d, done %zu, %zu rows written", got, done, written(status, n));
    check("stop_raised_during",
          got == PPSFDA_CALL_STOPPED && done < n && done % PPSFDA_STOP_ROWS == 0 && written(status, n) == done, detail);
    free(x);
    free(status);
}

int main(void)
{
    null_checks();
    stop_checks();
    return 0;
}
"""


@pytest.fixture(scope="module")
def lines(tmp_path_factory) -> dict[str, str]:
    """``name -> "ok" | "FAIL ..."`` for every check of the program."""
    build = tmp_path_factory.mktemp("c_safety")
    source, exe = build / "safety.c", build / "safety"
    source.write_text(PROGRAM)
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O0", "-pthread"]
    includes = ["-I", str(ROOT / "generated"), "-I", str(LIBRARY)]
    command = [GCC, *flags, *includes, str(source), str(LIBRARY / "ppsfda.c"), "-lm", "-o", str(exe)]
    built = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert built.returncode == 0, built.stderr
    ran = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120, check=False)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    return {name: rest.strip() for name, _, rest in (line.partition(" ") for line in ran.stdout.splitlines())}


@pytest.mark.parametrize(
    "name",
    [
        "row_null_P",
        "row_null_u",
        "row_null_d",
        "row_null_out",
        "rows_null_each",
        "rows_none_null_ok",
        "inputs_null_design",
        "inputs_null_inputs",
        "inputs_null_out",
        "inputs_optional_null",
    ],
)
def test_null_pointer_is_refused_with_a_status(lines: dict[str, str], name: str) -> None:
    """A NULL pointer that must not be NULL gives PPSFDA_CALL_NULL and nothing written;
    the optional ones (stop, done, unwanted fields, zero rows) are accepted."""
    assert lines.get(name) == "ok", lines.get(name, "not run")


@pytest.mark.parametrize("name", ["stop_raised_before", "stop_never_raised", "stop_raised_during"])
def test_stop_flag_stops_the_rows(lines: dict[str, str], name: str) -> None:
    """The stop flag ends ppsfda_solve_inputs at a block boundary with PPSFDA_CALL_STOPPED
    and the count of rows done, exactly the rows written; unraised, every row is solved."""
    assert lines.get(name) == "ok", lines.get(name, "not run")
