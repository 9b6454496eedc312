"""The contracts: every constant, code and order that Python and C must agree on.

This module is their one source.  The derivation writes them into
``generated/contracts.py`` and ``generated/contracts.h`` (:mod:`ppsfda_derive.emit.targets`),
which the runtime (``ppsfda_fast``), the C solver library and the tools read; no
literal of these is written anywhere else.  Argument names of the generated
functions are added by :mod:`ppsfda_derive.emit.targets` from the derivation itself.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Constant:
    """A named number.  ``c``: whether the C solver needs it (then ``PPSFDA_<NAME>``)."""

    name: str
    value: int | float | str | tuple[int | float | str, ...]
    doc: str
    c: bool = False


@dataclass(frozen=True)
class Code:
    """One member of a set of codes; ``text`` is what a user is told, where told."""

    name: str
    value: int
    doc: str
    text: str = ""
    fields: str = ""
    #: a degenerate row that is still solved (its modes are reported)
    solved: bool = True


@dataclass(frozen=True)
class Codes:
    """A set of codes: a Python constant per member, a C ``enum``."""

    name: str
    doc: str
    members: tuple[Code, ...]


#: the instruction sets the C library is compiled for (src/libppsfda/isa_*.c), each member's
#: text its name (``ppsfda_isa_name``, the values of ``PPSFDA_ISA``)
ISA = Codes(
    "ISA",
    "an instruction set the C library has a variant for (src/libppsfda/dispatch.c), from the least to the most",
    (
        Code("ISA_BASELINE", 0, "the compiler's default target (x86-64: SSE2)", "baseline"),
        Code("ISA_AVX2", 1, "AVX2, without FMA (x86 only)", "avx2"),
        Code("ISA_AVX512", 2, "AVX-512 F, DQ and VL, 512-bit vectors (x86 only)", "avx512"),
    ),
)

CONSTANTS: tuple[Constant, ...] = (
    # the octic and its roots
    Constant("DEGREE", 8, "degree of the octic in t2 (Eq. 37; Bezout's bound 2*2*2)", c=True),
    Constant(
        "BRANCH_STARTS",
        32,
        "starts of the every-branch pass: 8 roots times the 4 branch combinations of (t1, t3)",
        c=True,
    ),
    Constant("MAX_THREADS", 256, "most threads a batch is split over", c=True),
    Constant(
        "ABERTH_MAX_ITER",
        500,
        "iterations of the compiled Aberth-Ehrlich root finder before the row goes to the exact path",
        c=True,
    ),
    Constant(
        "STOP_ROWS",
        64,
        "rows a batch solves between two looks at its stop flag (an interrupt is seen within one such block)",
        c=True,
    ),
    Constant(
        "UNIT_TOL",
        8 * 2.0**-52,
        "the C library takes an axis u as a unit vector when | u.u - 1 | <= UNIT_TOL (a normalised vector is within "
        "3 EPS; JACOBIAN_ROUNDING's doubling covers |u| = 1 to rounding); else the call is refused (CALL_NOT_UNIT)",
        c=True,
    ),
    Constant(
        "WARM_OFFSET",
        2.0**-20,
        "a warm start of Aberth's iteration (the previous row's roots in the block) is moved by this times "
        "(1 + |z|) (1 + i) (l + 1) in lane l: off the real axis and apart, as the iteration needs",
        c=True,
    ),
    Constant(
        "BLOCK_ROWS",
        256,
        "rows of a batch's fixed blocks (row // BLOCK_ROWS): the candidates a row takes from earlier rows (sweep "
        "extrapolation) come from its own block only, so a result never depends on threads or chunks",
        c=True,
    ),
    # preconditioning (ppsfda_fast.engine.precondition)
    Constant(
        "CENTROID_WEIGHT",
        1e-10,
        "Tikhonov weight pulling the point nearest the three lines towards their points' centroid",
        c=True,
    ),
    Constant(
        "GRID_BITS",
        30,
        "the shifts and the centre are rounded to 2^-GRID_BITS of the problem's size, so exact rationals stay short",
        c=True,
    ),
    Constant(
        "SQRT2_ABOVE",
        float.fromhex("0x1.6a09e667f3bcdp+0"),
        "the double nearest sqrt(2), which lies above it: a double m in [1, 2) is above sqrt(2) exactly when m >= SQRT2_ABOVE (the integer nearest log2 of a size, exactly)",
        c=True,
    ),
    Constant(
        "PARALLEL_TOL",
        2.0**-50,
        "two unit axes with |u_i x u_j| at most this (4 ulp of 1) are parallel to rounding",
        c=True,
    ),
    # Kantorovich's test (ppsfda_fast.engine.kantorovich)
    Constant(
        "INVERSE_DEFECT_MAX",
        0.5,
        "the approximate inverse Y of the Jacobian is accepted when ||I - Y J|| (rounding included) is below this",
        c=True,
    ),
    Constant("POLISH_STEPS", 8, "most Newton steps of a real mode on the user's lines (the polish)", c=True),
    Constant("TINY", 1e-300, "floor of a size before its logarithm: a zero problem has no scale", c=True),
    Constant("NEWTON_STEPS", 6, "Newton steps over C^3 before Kantorovich's test gives up on a start", c=True),
    Constant(
        "LIPSCHITZ",
        8.0,
        "Lipschitz constant of the Jacobian of the distance equations (infinity norm): its entries' derivatives are bounded by 4 (1 + |u_i . u_j|) <= 8",
        c=True,
    ),
    Constant(
        "H_MAX",
        0.5,
        "Kantorovich's bound: h = beta * eta * L must not exceed 1/2 for a unique zero in the ball",
        c=True,
    ),
    Constant(
        "JACOBIAN_ROUNDING",
        24.0,
        "the computed Jacobian of the distance equations is within JACOBIAN_ROUNDING * EPS * span of the exact one "
        "(infinity norm; span_k = |Q_i|_1 + |Q_j|_1 + |t_i| + |t_j|): twice 4 gamma_6 <= 12.0001 EPS, derived in "
        "engine/kantorovich.py",
        c=True,
    ),
    Constant(
        "BOUND_ROUNDINGS",
        8,
        "every bound of Kantorovich's test is multiplied by 1 + BOUND_ROUNDINGS * EPS (1 - ... for a lower bound): it "
        "covers the rounding of an evaluation of at most BOUND_ROUNDINGS - 1 operations (gamma_n = n u / (1 - n u))",
        c=True,
    ),
    Constant(
        "EQUATION_ROUNDING",
        16.0,
        "the computed distance equations are within EQUATION_ROUNDING * EPS * (span_k^2 + d_k^2) of the exact ones "
        "(span_k as for JACOBIAN_ROUNDING): at most 11 roundings a term, gamma_11 < 5.6 EPS, derived in "
        "engine/kantorovich.py",
        c=True,
    ),
    # the exact path (ppsfda_fast.engine.certify)
    Constant(
        "PRECISIONS",
        (64, 128, 256, 512, 1024, 2048, 4096),
        "working precisions (bits) of the exact path, tried in turn",
    ),
    Constant("TIGHTEN_PRECISION", 256, "precision (bits) at which proved modes are tightened by Krawczyk's operator"),
    Constant("INFLATIONS", (4.0, 64.0, 1024.0), "inflation factors of a Krawczyk enclosure around a float zero"),
    Constant(
        "MAX_BITS",
        16384,
        "largest coefficient size (bits) of an exact octic the exact path takes on; beyond it the row is undecided",
    ),
    Constant(
        "SEPARATION_BITS",
        1024,
        "a factor whose roots Mahler's bound keeps 2^-SEPARATION_BITS apart is isolated by Arb's complex_roots; "
        "the others by the precision ladder alone (bounded work)",
    ),
    # input validation and tracking
    Constant(
        "MAX_MAGNITUDE",
        1e150,
        "largest magnitude of any input number: its squares and products stay finite in double",
        c=True,
    ),
    Constant(
        "VERTICAL_AXIS_TOL",
        1e-12,
        "|e3 x z_i| below this: z_i is vertical and the default limb frame takes x_i = e1 (Eqs. 16-19)",
    ),
    Constant(
        "BALL_WIDENING",
        1e-9,
        "relative widening of an Arb ball built from a float bound (the float rounding of the bound)",
    ),
    Constant("ECHO_CHARS", 200, "an input value or key echoed in a message is cut to this many characters"),
    Constant(
        "X_PERPENDICULAR_TOL",
        1e-5,
        "an explicit x_i whose dot product with z_i is at most this (an X typed to 6 decimals) is "
        "re-orthogonalised, with a note; beyond it, refused",
    ),
    Constant(
        "PAPER_BASE_TOL",
        1e-12,
        "how far A, z_i and the limb frames may be from the paper base's for the CGA octic to serve",
    ),
    Constant("COND_TOL", 1e6, "condition number of the passive Jacobian above which a tracked pose is near a fold"),
    Constant(
        "FOLD_WARN_STEPS",
        10,
        "a tracked pose approaches a fold when the passive Jacobian's smallest singular value, falling as it "
        "falls now, would vanish within this many steps",
    ),
    Constant(
        "BISECTION_STEPS",
        24,
        "halvings of a map's grid edge where the mode count changes: the singularity "
        "curve is found to 2^-24 of the edge",
    ),
    Constant("CLOSE_TOL", 1e-6, "relative distance at which two tracked modes are about to merge"),
    Constant(
        "SIDE_RESOLUTION",
        2.0**-52,
        "the smallest side d must be at least this (one ulp of 1) times the largest magnitude of A, d and the "
        "inputs: a shorter side is below the rounding of the lines' positions, and no float computation "
        "resolves the platform (every row would be undecided)",
    ),
    Constant(
        "MECHANISM_MAX_BYTES", 1_000_000, "largest mechanism file read (bytes): a larger one is refused before parsing"
    ),
    # outputs
    Constant(
        "SCHEMA_VERSION",
        3,
        "version of the documents ppsfda writes (solve --json, track, batch .zarr attributes); 3: track's steps "
        "carry certified, substeps and radius (the certified continuation) instead of slot and n_real",
    ),
    # certified tracking (engine/track_step.py, src/libppsfda/track.c)
    Constant(
        "BALL_UP",
        1.0 + 2.0**-50,
        "a radius of ball arithmetic computed in round-to-nearest by at most 6 operations on nonnegative numbers, "
        "times BALL_UP (then plus BALL_ETA), bounds its exact value: (1 + 8u)(1 - u) >= (1 - u)^-6, u = 2^-53",
        c=True,
    ),
    Constant(
        "BALL_ETA",
        2.0**-1000,
        "added to every radius of ball arithmetic: it covers the absolute errors of underflow (at most 2^-1075 an "
        "operation) that the relative bound does not",
        c=True,
    ),
    Constant(
        "TRACK_MIN_LEVEL",
        30,
        "a certified step halves its sub-interval of s on each failed Krawczyk test; below 2^-TRACK_MIN_LEVEL of the "
        "step it stops (a fold, or undecided)",
        c=True,
    ),
    Constant(
        "TRACK_MAX_SUBSTEPS",
        1024,
        "a certified step stops after this many proved sub-intervals of s (undecided, unless a fold is proved): "
        "it bounds a tick's work (each sub-interval costs one Krawczyk test and at most TRACK_MIN_LEVEL failed "
        "ones before it); a smooth step takes 1, a step that grazes a fold tens",
        c=True,
    ),
    Constant(
        "TRACK_NEWTON_STEPS",
        6,
        "most Newton steps on the predicted point at the end of each sub-interval of a certified step, before its "
        "enclosure (they only place the box: the proof is the Krawczyk test)",
        c=True,
    ),
    Constant(
        "TRACK_TUBE_ROWS",
        1024,
        "a batch of certified steps proves a tube ahead of a row: the straight segment of the inputs from the last "
        "row proved, this many times that row's step long, its lines' sides widened by TRACK_TUBE_WIDTH of their "
        "change along it; every later row inside the tube is continued by that one proof and its own point test",
        c=True,
    ),
    Constant(
        "TRACK_TUBE_WIDTH",
        2.0**-4,
        "the widening of a tube's sides (TRACK_TUBE_ROWS), relative to their largest change along the tube: the "
        "rows that leave the straight segment by up to about that much, as a curving trajectory does, stay in it",
        c=True,
    ),
    Constant(
        "NEWTON_SETTLED",
        2.0**-50,
        "a certified step's Newton steps stop after a step of at most this times the largest |t_i| (four ulps: "
        "the next step could only move t by rounding)",
        c=True,
    ),
    Constant(
        "NEWTON_AHEAD",
        4,
        "a certified step's Newton steps also stop where the next would be settled (NEWTON_SETTLED): after a step "
        "dx the distance equations are exactly |dx_i u_i - dx_j u_j|^2 <= 4 max|dx|^2 (unit u), so the next step is "
        "about at most NEWTON_AHEAD ||J^-1|| max|dx|^2 (a prediction: the point test proves the point)",
        c=True,
    ),
    Constant(
        "TRACK_SCALE_FREE",
        200,
        "a certified step runs in the units given while the largest magnitude of its lines and sides is "
        "2^e with |e| <= TRACK_SCALE_FREE; beyond, in units scaled by 2^-e (exact: the distance equations are "
        "homogeneous), so the adjugate's M^3 cannot overflow nor BALL_ETA swamp the residuals",
        c=True,
    ),
    Constant(
        "TRACK_GAMMA",
        2.0**-50 * (1.0 + 2.0**-49),
        "an upper bound of Higham's gamma_8 = 8u / (1 - 8u), u = 2^-53: an expression evaluated in round-to-nearest "
        "with at most 8 roundings on any path from a leaf lies within TRACK_GAMMA times its absolute-value twin "
        "of the exact value (no underflow; BALL_ETA covers that)",
        c=True,
    ),
    # checks of answers (the sweep and the tests): relative to the problem's scale
    Constant("MISS_TOL", 1e-7, "a known mode is missed when no reported mode lies within this (relative)"),
    Constant("RESIDUAL_TOL", 1e-9, "a reported mode is false when its residual exceeds this (relative)"),
    Constant("SAME_POSE_TOL", 1e-7, "two modes are the same pose within this (relative)"),
    Constant("RESIDUAL_GOAL", 1e-12, "residual every reported mode should reach (relative)"),
    Constant("MATCH_TOL", 1e-9, "a mode agrees with an exact reference within this (relative)"),
    # the C library's variants per instruction set (src/libppsfda/dispatch.c)
    Constant(
        "ISA_ENV",
        "PPSFDA_ISA",
        "the environment variable that forces the C library's variant: ISA_AUTO (or unset, or empty) for the "
        "best this CPU runs, else one of ISA_NAMES",
        c=True,
    ),
    Constant("ISA_AUTO", "auto", "the value of ISA_ENV that asks for the best variant this CPU runs", c=True),
    Constant("ISA_NAMES", tuple(m.text for m in ISA.members), "the name of each ISA code, indexed by the code", c=True),
)

SIDES: tuple[tuple[int, int], ...] = ((0, 1), (1, 2), (2, 0))
SIDES_DOC = "the side order: side k joins limbs SIDES[k] (Eqs. 23, 29, 30: d1 = |B1B2|, d2 = |B2B3|, d3 = |B3B1|)"

CODES: tuple[Codes, ...] = (
    Codes(
        "ROW",
        "status of a row of the compiled solver",
        (
            Code("ROW_OK", 0, "decided in floating point, the answer is written"),
            Code("ROW_EXACT", 1, "floating point could not decide: the row needs the exact path"),
            Code("ROW_NOT_FINITE", 2, "the octic's coefficients are not finite"),
            Code(
                "ROW_PARALLEL",
                3,
                "all three axes are parallel to rounding: undecided, the modes are not computable in doubles",
            ),
        ),
    ),
    Codes(
        "CALL",
        "what a call of the C library returns besides a row status (ppsfda.h)",
        (
            Code("CALL_DONE", 0, "every row asked for was solved"),
            Code("CALL_NULL", -1, "a pointer that must not be NULL was NULL: nothing was read or written"),
            Code("CALL_STOPPED", -2, "the stop flag was raised: only the rows reported done were solved"),
            Code(
                "CALL_ISA",
                -3,
                "PPSFDA_ISA names no variant, or one this build or CPU cannot run: nothing was read or written",
            ),
            Code(
                "CALL_NOT_UNIT",
                -4,
                "an axis (a line's direction u_i, or a design's w_i, z_i) is not a unit vector to UNIT_TOL: the bounds "
                "of the proof (LIPSCHITZ, the generated rounding bounds) assume |u_i| = 1; nothing was written",
            ),
        ),
    ),
    Codes(
        "PATH",
        "how a row was decided",
        (
            Code("PATH_DIRECT", 0, "one Newton start per root of the octic, all 8 zeros verified"),
            Code("PATH_BRANCHES", 1, "every branch combination at every root (clusters)"),
            Code("PATH_EXACT", 2, "the exact path (python-flint)"),
            Code(
                "PATH_EXTRAPOLATED",
                3,
                "sweep order: the zeros of the block's previous rows extrapolated in C^3, all 8 verified as they are "
                "(no octic)",
            ),
        ),
    ),
    Codes(
        "TRACK",
        "what one certified step of tracking (ppsfda_track_step, engine/track_step.py) ends with",
        (
            Code(
                "TRACK_CONTINUED",
                0,
                "the mode is continued to the step's end inputs: for every s in [0, 1] a Krawczyk box holds exactly "
                "one zero, the boxes of successive sub-intervals nest at their common s, so the zero reported is the "
                "continuation of the one given",
            ),
            Code(
                "TRACK_FOLD",
                1,
                "the continuation stops inside the step where the Jacobian's enclosure contains singular matrices, "
                "and the verified solves at both ends prove that real modes are lost within the step (a fold)",
            ),
            Code(
                "TRACK_UNDECIDED",
                2,
                "the continuation stops inside the step (its sub-interval fell below 2^-TRACK_MIN_LEVEL, or it took "
                "TRACK_MAX_SUBSTEPS sub-intervals) and no fold is proved: the mode is not reported",
            ),
            Code(
                "TRACK_NEEDS_EXACT",
                3,
                "the continuation stops where the Jacobian's enclosure contains singular matrices, and the verified "
                "float solve of an end of the step needs the exact path to count the real modes (the C library "
                "stops there; the Python API decides it)",
            ),
            Code(
                "TRACK_NOT_RUN",
                4,
                "a row of a batch of steps (ppsfda_track_inputs) that was not stepped: an earlier row was not "
                "continued, or the stop flag was raised; nothing of it is written but its status (NaN)",
            ),
            Code(
                "TRACK_OUT_OF_RANGE",
                5,
                "the step's inputs are not finite or beyond MAX_MAGNITUDE in magnitude (as the Python API refuses "
                "them), or the lines they give (P_i = A_i + x_i along the moving axis) are not finite: refused "
                "before any solve, the state is left as it was (s = 0, the state's enclosure)",
            ),
        ),
    ),
    Codes(
        "METHOD",
        "the octic that served a row (the batch outputs' method field)",
        (
            Code("METHOD_UNIVERSAL", 0, "the universal octic over the side invariants (any base)"),
            Code("METHOD_CGA", 1, "the CGA octic of Eq. 37 (the paper base)"),
        ),
    ),
    Codes(
        "DEGENERATE",
        "why a row is degenerate; rows with DEGENERATE_COPLANAR are still solved (roots at infinity)",
        (
            Code("DEGENERATE_NONE", 0, "a regular row"),
            Code(
                "DEGENERATE_COPLANAR",
                1,
                "coplanar axes",
                "the leading coefficient a8 = 16 det(Gram(u1, u2, u3))^2 vanishes: the three line directions "
                "are coplanar and some roots are at infinity",
                "Z, X, gamma",
            ),
            Code(
                "DEGENERATE_NOT_FINITE",
                2,
                "coefficients not finite",
                "the octic's coefficients are not finite",
                "A, Z, X, gamma, d, inputs (too large?)",
                solved=False,
            ),
            Code(
                "DEGENERATE_PARALLEL",
                3,
                "parallel axes",
                "all three axes are parallel to rounding (|u_i x u_j| <= 4 eps): the modes are not computable "
                "in doubles (and the platform may slide along the axes freely)",
                "Z, X, gamma",
                solved=False,
            ),
        ),
    ),
    ISA,
)

#: the degenerate code a row status means (ROW name -> DEGENERATE name)
ROW_DEGENERATE: dict[str, str] = {
    "ROW_OK": "DEGENERATE_NONE",
    "ROW_EXACT": "DEGENERATE_NONE",
    "ROW_NOT_FINITE": "DEGENERATE_NOT_FINITE",
    "ROW_PARALLEL": "DEGENERATE_PARALLEL",
}
