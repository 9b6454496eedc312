/* ppsfda_fast.engine._fastmodes: the CPython binding of libppsfda (src/libppsfda).
 *
 * solve_rows(P, u, d, cga, roots, real, travels, residual, residual_raw, status, path)
 * runs ppsfda_solve_rows on n rows, without the GIL.  The Python side
 * (ppsfda_fast/engine/compiled.py) allocates every array; each is checked here
 * through the buffer protocol (C-contiguous, format, item size, ndim and shape;
 * outputs writable), and a mismatch raises ValueError naming the argument.
 * solve_inputs solves in worker threads while the calling thread watches for
 * signals: a handler that raises (Ctrl-C) stops the rows within one block of
 * PPSFDA_STOP_ROWS and the call raises it (a call of at most PPSFDA_STOP_ROWS rows,
 * one solve, runs in the calling thread: no thread to start).  isa() names the instruction set the
 * library's next call runs (ppsfda_isa).  When the environment variable PPSFDA_ISA
 * asks for one that does not run here, every function raises one line naming it
 * (ppsfda_fast.errors.InputError) and nothing is solved.  track_start and track_inputs
 * run the certified steps of tracking (src/libppsfda/track.c), the latter in a worker
 * thread watched as solve_inputs' (run_watched): Ctrl-C stops it within PPSFDA_STOP_ROWS
 * rows and the call raises it.  float_texts writes Python's repr of doubles, as the track
 * JSON needs them, by float_repr.c; repr_by_integers tells which it decides itself.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdio.h>
#include <string.h>
#ifdef _WIN32
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <pthread.h>
#include <time.h>
#endif

#include "float_repr.h"
#include "ppsfda.h"

/* one argument: its name, the native struct code of its items ("d", "Zd", "b", "i"),
 * its item size, the numpy dtype for messages, ndim and shape after the row count */
typedef struct {
    const char *name, *code, *dtype;
    Py_ssize_t itemsize;
    int ndim;  /* including the leading n */
    Py_ssize_t tail[3];
    int writable;
} Spec;

static const Spec SPECS[] = {
    {"P", "d", "float64", sizeof(double), 3, {3, 3}, 0},
    {"u", "d", "float64", sizeof(double), 3, {3, 3}, 0},
    {"d", "d", "float64", sizeof(double), 2, {3, 0}, 0},
    {"roots", "Zd", "complex128", 2 * sizeof(double), 2, {PPSFDA_DEGREE, 0}, 1},
    {"real", "b", "int8", sizeof(signed char), 2, {PPSFDA_DEGREE, 0}, 1},
    {"travels", "d", "float64", sizeof(double), 3, {PPSFDA_DEGREE, 3}, 1},
    {"residual", "d", "float64", sizeof(double), 2, {PPSFDA_DEGREE, 0}, 1},
    {"residual_raw", "d", "float64", sizeof(double), 2, {PPSFDA_DEGREE, 0}, 1},
    {"status", "i", "intc", sizeof(int), 1, {0, 0}, 1},
    {"path", "b", "int8", sizeof(signed char), 1, {0, 0}, 1},
};
enum { N_ARGS = sizeof SPECS / sizeof SPECS[0] };

/* solve_inputs: the design (one mechanism) and the batch's inputs and outputs */
static const Spec DESIGN_SPECS[] = {
    {"A", "d", "float64", sizeof(double), 2, {3, 0}, 0},
    {"w", "d", "float64", sizeof(double), 2, {3, 0}, 0},
    {"z", "d", "float64", sizeof(double), 2, {3, 0}, 0},
    {"d", "d", "float64", sizeof(double), 1, {0, 0}, 0},
};
static const Spec BATCH_SPECS[] = {
    {"inputs", "d", "float64", sizeof(double), 2, {3, 0}, 0},
    {"roots", "Zd", "complex128", 2 * sizeof(double), 2, {PPSFDA_DEGREE, 0}, 1},
    {"real", "b", "int8", sizeof(signed char), 2, {PPSFDA_DEGREE, 0}, 1},
    {"n_real", "i", "intc", sizeof(int), 1, {0, 0}, 1},
    {"t", "d", "float64", sizeof(double), 3, {PPSFDA_DEGREE, 3}, 1},
    {"l", "d", "float64", sizeof(double), 3, {PPSFDA_DEGREE, 3}, 1},
    {"B", "d", "float64", sizeof(double), 4, {PPSFDA_DEGREE, 3, 3}, 1},
    {"rotation", "d", "float64", sizeof(double), 4, {PPSFDA_DEGREE, 3, 3}, 1},
    {"position", "d", "float64", sizeof(double), 3, {PPSFDA_DEGREE, 3}, 1},
    {"residual", "d", "float64", sizeof(double), 2, {PPSFDA_DEGREE, 0}, 1},
    {"residual_raw", "d", "float64", sizeof(double), 2, {PPSFDA_DEGREE, 0}, 1},
    {"status", "i", "intc", sizeof(int), 1, {0, 0}, 1},
    {"path", "b", "int8", sizeof(signed char), 1, {0, 0}, 1},
};
enum { N_DESIGN = sizeof DESIGN_SPECS / sizeof DESIGN_SPECS[0], N_BATCH = sizeof BATCH_SPECS / sizeof BATCH_SPECS[0] };

/* "(5, 8, 3)" / "(5,)" into buf; with unknown_n the first dimension is "n" */
static void format_shape(char *buf, size_t size, int ndim, const Py_ssize_t *shape, int unknown_n)
{
    int at = snprintf(buf, size, unknown_n ? "(n" : "(%zd", shape[0]);
    for (int k = 1; k < ndim && at >= 0 && (size_t)at < size; ++k)
        at += snprintf(buf + at, size - (size_t)at, ", %zd", shape[k]);
    if (at >= 0 && (size_t)at < size) snprintf(buf + at, size - (size_t)at, ndim == 1 ? ",)" : ")");
}

/* the current exception's text (a new reference, or NULL), the exception cleared */
static PyObject *take_error_text(void)
{
#if PY_VERSION_HEX >= 0x030C0000
    PyObject *exc = PyErr_GetRaisedException(), *text = exc != NULL ? PyObject_Str(exc) : NULL;
    Py_XDECREF(exc);
#else
    PyObject *type, *value, *trace, *text = NULL;
    PyErr_Fetch(&type, &value, &trace);
    PyErr_NormalizeException(&type, &value, &trace);
    if (value != NULL) text = PyObject_Str(value);
    Py_XDECREF(type); Py_XDECREF(value); Py_XDECREF(trace);
#endif
    PyErr_Clear();
    return text;
}

/* the buffer's format is the native `code`: an optional byte-order prefix that
 * means native order and size ('@', '=', or '<' / '>' matching this machine) */
static int format_is(const char *format, const char *code)
{
    if (format == NULL) format = "B";
    const int little = PY_LITTLE_ENDIAN;
    if (format[0] == '@' || format[0] == '=' || (format[0] == '<' && little) || (format[0] == '>' && !little))
        ++format;
    return strcmp(format, code) == 0;
}

/* get and check buffer k of SPECS; n < 0: take n from its first dimension */
static int get_buffer(PyObject *obj, const Spec *s, Py_ssize_t *n, Py_buffer *view)
{
    int flags = PyBUF_FORMAT | PyBUF_ND | PyBUF_C_CONTIGUOUS | (s->writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) {
        PyObject *text = take_error_text();
        PyErr_Format(PyExc_ValueError, "%s: expected a %sC-contiguous %s array, got %s (%S)", s->name,
                     s->writable ? "writable " : "", s->dtype, Py_TYPE(obj)->tp_name,
                     text != NULL ? text : Py_None);
        Py_XDECREF(text);
        return 0;
    }
    if (!format_is(view->format, s->code) || view->itemsize != s->itemsize) {
        PyErr_Format(PyExc_ValueError, "%s: expected %s (format '%s', itemsize %zd), got format '%s' (itemsize %zd)",
                     s->name, s->dtype, s->code, s->itemsize, view->format ? view->format : "B", view->itemsize);
        goto fail;
    }
    Py_ssize_t want[4] = {*n, s->tail[0], s->tail[1], s->tail[2]};
    int ok = view->ndim == s->ndim;
    if (ok && *n < 0) want[0] = view->shape[0];
    for (int c = 0; ok && c < s->ndim; ++c) ok = view->shape[c] == want[c];
    if (!ok) {
        char expected[64], got[96];
        format_shape(expected, sizeof expected, s->ndim, want, want[0] < 0);
        if (view->ndim == 0) snprintf(got, sizeof got, "()");
        else if (view->ndim <= 8) format_shape(got, sizeof got, view->ndim, view->shape, 0);
        else snprintf(got, sizeof got, "%d dimensions", view->ndim);
        PyErr_Format(PyExc_ValueError, "%s: expected shape %s, got %s", s->name, expected, got);
        goto fail;
    }
    *n = want[0];
    return 1;
fail:
    PyBuffer_Release(view);
    return 0;
}

/* the names of the variants that run here, ", "-separated, into buf */
static void names_running(char *buf, size_t size)
{
    buf[0] = '\0';
    for (int isa = 0; ppsfda_isa_name(isa) != NULL; ++isa)
        if (ppsfda_isa_runs(isa)) {
            size_t at = strlen(buf);
            snprintf(buf + at, size - at, "%s%s", at ? ", " : "", ppsfda_isa_name(isa));
        }
}

/* Raise the one-line refusal of PPSFDA_ISA (what ppsfda_isa refused: an unknown value, or
 * a variant that does not run here) as ppsfda_fast.errors.InputError, the value echoed by
 * ppsfda_fast.errors.shown (a ValueError and repr when the package does not import);
 * returns NULL. */
static PyObject *refuse_isa(void)
{
    const char *want = getenv(PPSFDA_ISA_ENV);
    PyObject *errors = PyImport_ImportModule("ppsfda_fast.errors");
    if (errors == NULL) PyErr_Clear();
    PyObject *type = errors != NULL ? PyObject_GetAttrString(errors, "InputError") : NULL;
    PyObject *shown = errors != NULL ? PyObject_GetAttrString(errors, "shown") : NULL;
    Py_XDECREF(errors);
    PyErr_Clear();
    PyObject *value = PyUnicode_DecodeFSDefault(want != NULL ? want : "");
    PyObject *echo = value == NULL ? NULL
                     : shown != NULL ? PyObject_CallFunctionObjArgs(shown, value, NULL)
                                     : PyObject_Repr(value);
    Py_XDECREF(shown);
    Py_XDECREF(value);
    if (echo == NULL) {
        Py_XDECREF(type);
        return NULL;
    }
    char runs[128], every[128] = PPSFDA_ISA_AUTO;
    names_running(runs, sizeof runs);
    int known = 0;
    for (int isa = 0; ppsfda_isa_name(isa) != NULL; ++isa) {
        size_t at = strlen(every);
        snprintf(every + at, sizeof every - at, ", %s", ppsfda_isa_name(isa));
        known |= want != NULL && strcmp(want, ppsfda_isa_name(isa)) == 0;
    }
    PyObject *message = known ? PyUnicode_FromFormat("%s: %U does not run here (this build on this CPU runs %s)",
                                                     PPSFDA_ISA_ENV, echo, runs)
                              : PyUnicode_FromFormat("%s: must be one of %s, got %U", PPSFDA_ISA_ENV, every, echo);
    Py_DECREF(echo);
    if (message != NULL) PyErr_SetObject(type != NULL ? type : PyExc_ValueError, message);
    Py_XDECREF(message);
    Py_XDECREF(type);
    return NULL;
}

static PyObject *isa(PyObject *self, PyObject *args)
{
    (void)self;
    (void)args;
    int code = ppsfda_isa();
    if (code < 0) return refuse_isa();
    return PyUnicode_FromString(ppsfda_isa_name(code));
}

static PyObject *solve_rows(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *obj[N_ARGS];
    Py_buffer view[N_ARGS];
    int cga;
    if (!PyArg_ParseTuple(args, "OOOpOOOOOOO:solve_rows", &obj[0], &obj[1], &obj[2], &cga, &obj[3], &obj[4],
                          &obj[5], &obj[6], &obj[7], &obj[8], &obj[9]))
        return NULL;
    Py_ssize_t n = -1;
    int got = 0, code = PPSFDA_CALL_DONE;
    while (got < N_ARGS && get_buffer(obj[got], &SPECS[got], &n, &view[got])) ++got;
    if (got == N_ARGS) {
        Py_BEGIN_ALLOW_THREADS
        code = ppsfda_solve_rows((size_t)n, view[0].buf, view[1].buf, view[2].buf, cga, view[3].buf, view[4].buf,
                                 view[5].buf, view[6].buf, view[7].buf, view[8].buf, view[9].buf);
        Py_END_ALLOW_THREADS
    }
    for (int k = 0; k < got; ++k) PyBuffer_Release(&view[k]);
    if (got < N_ARGS) return NULL;
    if (code == PPSFDA_CALL_ISA) return refuse_isa();
    if (code == PPSFDA_CALL_NOT_UNIT) {
        PyErr_SetString(PyExc_ValueError, "u: every axis must be a unit vector (|u.u - 1| <= PPSFDA_UNIT_TOL)");
        return NULL;
    }
    Py_RETURN_NONE;
}

/* Threads: the one layer over POSIX threads and, under _WIN32, Win32's (CreateThread,
 * a CRITICAL_SECTION and a CONDITION_VARIABLE, Vista and later).  A thread runs
 * run_share (below) on its Share; a Lock and a Cond guard the count of running shares.
 * The Win32 branch is not compiled by this project's CI (no MSVC there). */
typedef struct Share Share;
static void run_share(Share *sh);
#ifdef _WIN32
typedef HANDLE Thread;
typedef CRITICAL_SECTION Lock;
typedef CONDITION_VARIABLE Cond;
static DWORD WINAPI thread_main(LPVOID arg) { run_share(arg); return 0; }
static int thread_start(Thread *t, Share *sh) { return (*t = CreateThread(NULL, 0, thread_main, sh, 0, NULL)) != NULL; }
static void thread_join(Thread t) { WaitForSingleObject(t, INFINITE); CloseHandle(t); }
static void lock_init(Lock *l) { InitializeCriticalSection(l); }
static void lock_free(Lock *l) { DeleteCriticalSection(l); }
static void lock_take(Lock *l) { EnterCriticalSection(l); }
static void lock_give(Lock *l) { LeaveCriticalSection(l); }
static void cond_init(Cond *c) { InitializeConditionVariable(c); }
static void cond_free(Cond *c) { (void)c; }  /* a CONDITION_VARIABLE holds no resource */
static void cond_signal(Cond *c) { WakeConditionVariable(c); }
static void cond_wait(Cond *c, Lock *l) { SleepConditionVariableCS(c, l, INFINITE); }
/* wait on c (l held) for at most ms milliseconds: woken, timed out or spuriously */
static void cond_wait_ms(Cond *c, Lock *l, long ms) { SleepConditionVariableCS(c, l, (DWORD)ms); }
#else
typedef pthread_t Thread;
typedef pthread_mutex_t Lock;
typedef pthread_cond_t Cond;
static void *thread_main(void *arg) { run_share(arg); return NULL; }
static int thread_start(Thread *t, Share *sh) { return pthread_create(t, NULL, thread_main, sh) == 0; }
static void thread_join(Thread t) { pthread_join(t, NULL); }
static void lock_init(Lock *l) { pthread_mutex_init(l, NULL); }
static void lock_free(Lock *l) { pthread_mutex_destroy(l); }
static void lock_take(Lock *l) { pthread_mutex_lock(l); }
static void lock_give(Lock *l) { pthread_mutex_unlock(l); }
static void cond_init(Cond *c) { pthread_cond_init(c, NULL); }
static void cond_free(Cond *c) { pthread_cond_destroy(c); }
static void cond_signal(Cond *c) { pthread_cond_signal(c); }
static void cond_wait(Cond *c, Lock *l) { pthread_cond_wait(c, l); }
static void cond_wait_ms(Cond *c, Lock *l, long ms)
{
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    until.tv_nsec += ms * 1000000L;
    if (until.tv_nsec >= 1000000000L) { until.tv_sec += until.tv_nsec / 1000000000L; until.tv_nsec %= 1000000000L; }
    pthread_cond_timedwait(c, l, &until);
}
#endif

/* a batch solved by shares, and one thread's share of it: rows [first, first + count) */
typedef struct {
    volatile int stop;  /* raised by the caller's thread on a signal: the shares end at their next block */
    Lock lock;
    Cond finished;
    int running;        /* shares not yet finished */
} Batch;
struct Share {
    int (*work)(Share *sh);  /* the library's call on the share: solve_share or track_share */
    const ppsfda_design *design;
    const double *inputs;
    const ppsfda_batch *out;               /* solve_share's outputs */
    ppsfda_track_state *state;             /* track_share's state and outputs */
    const ppsfda_track_batch *track_out;
    size_t first, count;
    Batch *batch;
    int code;  /* what the call returned */
};

/* ppsfda_solve_inputs on the share's rows, stopped by the batch's flag */
static int solve_share(Share *sh)
{
    return ppsfda_solve_inputs(sh->design, sh->inputs, sh->first, sh->count, sh->out, &sh->batch->stop, NULL);
}

/* ppsfda_track_inputs on the share's rows (a whole trajectory), stopped by the batch's flag */
static int track_share(Share *sh)
{
    return ppsfda_track_inputs(sh->design, sh->state, sh->inputs, sh->count, sh->track_out, &sh->batch->stop, NULL);
}

static void run_share(Share *sh)
{
    sh->code = sh->work(sh);
    lock_take(&sh->batch->lock);
    if (--sh->batch->running == 0) cond_signal(&sh->batch->finished);
    lock_give(&sh->batch->lock);
}

/* wait, the GIL released, until every share has finished; every SIGNAL_POLL_MS (or when a
 * share finishes) the GIL is taken to run the Python signal handlers (PyErr_CheckSignals),
 * and when one raises (a KeyboardInterrupt, the CLI's stop) the shares are stopped at
 * their next block of rows.  Returns 0 with the handler's exception set when stopped, else 1. */
enum { SIGNAL_POLL_MS = 50 };
static int wait_for_shares(Batch *batch)
{
    int interrupted = 0, left;
    do {
        Py_BEGIN_ALLOW_THREADS
        lock_take(&batch->lock);
        if (interrupted) {
            while (batch->running > 0) cond_wait(&batch->finished, &batch->lock);
        } else if (batch->running > 0) {
            cond_wait_ms(&batch->finished, &batch->lock, SIGNAL_POLL_MS);
        }
        left = batch->running;
        lock_give(&batch->lock);
        Py_END_ALLOW_THREADS
        if (left > 0 && PyErr_CheckSignals() < 0) {  /* the handler's exception stays set */
            batch->stop = 1;
            interrupted = 1;
        }
    } while (left > 0);
    return !interrupted;
}

/* Run the shares, one worker thread each (this thread when none can be had, or when they
 * run at most PPSFDA_STOP_ROWS rows), while this thread (holding the GIL) watches for
 * signals (wait_for_shares).  Returns 0 with the
 * handler's exception set when a signal handler raised (the shares stopped within their
 * next PPSFDA_STOP_ROWS rows), else 1, each share's code set. */
static int run_watched(Share *shares, int threads, Batch *batch)
{
    lock_init(&batch->lock);
    cond_init(&batch->finished);
    batch->running = threads;
    size_t rows = 0;  /* the rows the shares run, a block's earlier rows replayed included */
    for (int k = 0; k < threads; ++k) rows += shares[k].first % PPSFDA_BLOCK_ROWS + shares[k].count;
    if (rows <= PPSFDA_STOP_ROWS) {
        /* no more rows than a stop is checked by (one solve): run here, the GIL released,
         * without a thread to start, join and watch (most of a solve's time); a signal's
         * handler runs as the call returns, when a worker would have been stopped no sooner */
        Py_BEGIN_ALLOW_THREADS
        for (int k = 0; k < threads; ++k) run_share(&shares[k]);
        Py_END_ALLOW_THREADS
        cond_free(&batch->finished);
        lock_free(&batch->lock);
        return 1;
    }
    Thread ids[PPSFDA_MAX_THREADS];
    int started[PPSFDA_MAX_THREADS] = {0};
    for (int k = 0; k < threads; ++k) started[k] = thread_start(&ids[k], &shares[k]);
    Py_BEGIN_ALLOW_THREADS
    for (int k = 0; k < threads; ++k)
        if (!started[k]) run_share(&shares[k]);  /* no thread to be had: this one does it */
    Py_END_ALLOW_THREADS
    int ok = wait_for_shares(batch);
    Py_BEGIN_ALLOW_THREADS
    for (int k = 0; k < threads; ++k)
        if (started[k]) thread_join(ids[k]);
    Py_END_ALLOW_THREADS
    cond_free(&batch->finished);
    lock_free(&batch->lock);
    return ok;
}

/* rows first .. n - 1 split into `threads` contiguous ranges of whole blocks of
 * PPSFDA_BLOCK_ROWS (but the first and last), one worker thread each, while this thread
 * (holding the GIL) watches for signals; a row's result does not depend on the split (a
 * range that starts inside a block replays its earlier rows: ppsfda_solve_inputs).
 * Returns 0 with the Python exception set when a signal handler raised or a share was
 * refused its instruction set (PPSFDA_ISA changed during the call). */
static int solve_threaded(const ppsfda_design *design, const double *inputs, size_t first, size_t n, int threads,
                          const ppsfda_batch *out)
{
    size_t blocks = (n + PPSFDA_BLOCK_ROWS - 1) / PPSFDA_BLOCK_ROWS - first / PPSFDA_BLOCK_ROWS;
    if (threads < 1) threads = 1;
    if (threads > PPSFDA_MAX_THREADS) threads = PPSFDA_MAX_THREADS;
    if ((size_t)threads > blocks) threads = blocks > 0 ? (int)blocks : 1;
    Batch batch = {.stop = 0};
    Share shares[PPSFDA_MAX_THREADS];
    size_t at = first, block = first / PPSFDA_BLOCK_ROWS;
    for (int k = 0; k < threads; ++k) {
        block += blocks / (size_t)threads + ((size_t)k < blocks % (size_t)threads);
        size_t end = k == threads - 1 || block * PPSFDA_BLOCK_ROWS > n ? n : block * PPSFDA_BLOCK_ROWS;
        shares[k] = (Share){solve_share, design, inputs, out, NULL, NULL, at, end - at, &batch, PPSFDA_CALL_DONE};
        at = end;
    }
    if (!run_watched(shares, threads, &batch)) return 0;
    for (int k = 0; k < threads; ++k) {
        if (shares[k].code == PPSFDA_CALL_ISA) {
            refuse_isa();
            return 0;
        }
        if (shares[k].code == PPSFDA_CALL_NOT_UNIT) {
            PyErr_SetString(PyExc_ValueError, "w, z: every axis must be a unit vector (|u.u - 1| <= PPSFDA_UNIT_TOL)");
            return 0;
        }
    }
    return 1;
}

/* a float64 array of the design: its data copied into dst (count doubles) */
static int design_array(PyObject *obj, const Spec *s, Py_ssize_t len, double *dst)
{
    Py_buffer view;
    Py_ssize_t n = s->ndim == 1 ? len : 3;
    if (!get_buffer(obj, s, &n, &view)) return 0;
    memcpy(dst, view.buf, (size_t)view.len);
    PyBuffer_Release(&view);
    return 1;
}

/* the design from its four arrays and the two flags (solve_inputs, track_start, track_inputs) */
static int read_design(PyObject *A, PyObject *w, PyObject *z, PyObject *d, int actuated_t, int cga,
                       ppsfda_design *design)
{
    design->actuated_t = actuated_t;
    design->cga = cga;
    return design_array(A, &DESIGN_SPECS[0], 3, &design->A[0][0]) && design_array(w, &DESIGN_SPECS[1], 3, &design->w[0][0])
           && design_array(z, &DESIGN_SPECS[2], 3, &design->z[0][0]) && design_array(d, &DESIGN_SPECS[3], 3, design->d);
}

static PyObject *solve_inputs(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *A, *w, *z, *d, *obj[N_BATCH];
    int actuated_t, cga, threads;
    Py_ssize_t first;
    if (!PyArg_ParseTuple(args, "OOOOppinOOOOOOOOOOOOO:solve_inputs", &A, &w, &z, &d, &actuated_t, &cga, &threads,
                          &first, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4], &obj[5], &obj[6], &obj[7], &obj[8], &obj[9],
                          &obj[10], &obj[11], &obj[12]))
        return NULL;
    ppsfda_design design;
    if (!read_design(A, w, z, d, actuated_t, cga, &design)) return NULL;
    Py_buffer view[N_BATCH];
    void *buf[N_BATCH] = {NULL};
    int held[N_BATCH] = {0}, ok = 1;
    Py_ssize_t n = -1;
    for (int k = 0; k < N_BATCH && ok; ++k) {
        if (obj[k] == Py_None && k > 0 && BATCH_SPECS[k].writable) continue;  /* a field not wanted */
        ok = get_buffer(obj[k], &BATCH_SPECS[k], &n, &view[k]);
        held[k] = ok;
        if (ok) buf[k] = view[k].buf;
    }
    if (ok && (first < 0 || first > n)) {
        PyErr_Format(PyExc_ValueError, "first: must be between 0 and the %zd rows, got %zd", n, first);
        ok = 0;
    }
    if (ok && ppsfda_isa() < 0) {  /* before any thread starts */
        refuse_isa();
        ok = 0;
    }
    if (ok && buf[11] == NULL) {
        PyErr_SetString(PyExc_ValueError, "status: required (a row that is not OK needs the exact path)");
        ok = 0;
    }
    if (ok) {
        ppsfda_batch out = {buf[1], buf[2], buf[3], buf[4], buf[5], buf[6], buf[7], buf[8], buf[9], buf[10], buf[11],
                            buf[12]};
        ok = solve_threaded(&design, buf[0], (size_t)first, (size_t)n, threads, &out);  /* releases the GIL itself */
    }
    for (int k = 0; k < N_BATCH; ++k)
        if (held[k]) PyBuffer_Release(&view[k]);
    if (!ok) return NULL;
    Py_RETURN_NONE;
}

/* -- certified tracking (src/libppsfda/track.c): track_start, track_inputs ----------------- */

/* the state's and the trajectory's arrays, then the outputs of ppsfda_track_batch's fields */
static const Spec TRACK_SPECS[] = {
    {"start", "d", "float64", sizeof(double), 1, {0, 0}, 0},
    {"passive", "d", "float64", sizeof(double), 1, {0, 0}, 0},
    {"inputs", "d", "float64", sizeof(double), 2, {3, 0}, 0},
    {"status", "i", "intc", sizeof(int), 1, {0, 0}, 1},
    {"substeps", "i", "intc", sizeof(int), 1, {0, 0}, 1},
    {"s", "d", "float64", sizeof(double), 1, {0, 0}, 1},
    {"passive_out", "d", "float64", sizeof(double), 2, {3, 0}, 1},
    {"radius_out", "d", "float64", sizeof(double), 1, {0, 0}, 1},
    {"t", "d", "float64", sizeof(double), 2, {3, 0}, 1},
    {"l", "d", "float64", sizeof(double), 2, {3, 0}, 1},
    {"B", "d", "float64", sizeof(double), 3, {3, 3}, 1},
    {"residual", "d", "float64", sizeof(double), 1, {0, 0}, 1},
};
enum { N_TRACK = sizeof TRACK_SPECS / sizeof TRACK_SPECS[0] };

/* a negative return of the library as the exception it means; NULL */
static PyObject *refuse_call(int code)
{
    if (code == PPSFDA_CALL_ISA) return refuse_isa();
    if (code == PPSFDA_CALL_NOT_UNIT)
        PyErr_SetString(PyExc_ValueError, "w, z: every axis must be a unit vector (|u.u - 1| <= PPSFDA_UNIT_TOL)");
    else
        PyErr_Format(PyExc_ValueError, "libppsfda refused the call (%d)", code);
    return NULL;
}

static PyObject *track_start(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *A, *w, *z, *d, *start, *passive;
    int actuated_t, cga;
    if (!PyArg_ParseTuple(args, "OOOOppOO:track_start", &A, &w, &z, &d, &actuated_t, &cga, &start, &passive))
        return NULL;
    ppsfda_design design;
    double x[3], t[3];
    if (!read_design(A, w, z, d, actuated_t, cga, &design) || !design_array(start, &TRACK_SPECS[0], 3, x)
        || !design_array(passive, &TRACK_SPECS[1], 3, t))
        return NULL;
    ppsfda_track_state state;
    int status = ppsfda_track_start(&design, x, t, &state);
    if (status < 0) return refuse_call(status);
    if (status != PPSFDA_TRACK_CONTINUED) Py_RETURN_NONE;
    return PyFloat_FromDouble(state.radius);
}

static PyObject *track_inputs(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *A, *w, *z, *d, *obj[N_TRACK];
    int actuated_t, cga;
    double radius;
    if (!PyArg_ParseTuple(args, "OOOOppOOdOOOOOOOOOO:track_inputs", &A, &w, &z, &d, &actuated_t, &cga, &obj[0],
                          &obj[1], &radius, &obj[2], &obj[3], &obj[4], &obj[5], &obj[6], &obj[7], &obj[8], &obj[9],
                          &obj[10], &obj[11]))
        return NULL;
    ppsfda_design design;
    ppsfda_track_state state;
    memset(&state, 0, sizeof state);  /* filled by hand: no tube yet (ppsfda.h) */
    state.radius = radius;
    if (!read_design(A, w, z, d, actuated_t, cga, &design) || !design_array(obj[0], &TRACK_SPECS[0], 3, state.inputs)
        || !design_array(obj[1], &TRACK_SPECS[1], 3, state.passive))
        return NULL;
    Py_buffer view[N_TRACK];
    void *buf[N_TRACK] = {NULL};
    int held[N_TRACK] = {0}, ok = 1, code = PPSFDA_CALL_DONE;
    Py_ssize_t n = -1;
    for (int k = 2; k < N_TRACK && ok; ++k) {
        ok = get_buffer(obj[k], &TRACK_SPECS[k], &n, &view[k]);
        held[k] = ok;
        if (ok) buf[k] = view[k].buf;
    }
    if (ok && ppsfda_isa() < 0) {  /* a stalled step solves its ends */
        refuse_isa();
        ok = 0;
    }
    if (ok) {
        ppsfda_track_batch out = {buf[3], buf[4], buf[5], buf[6], buf[7], buf[8], buf[9], buf[10], buf[11]};
        Batch batch = {.stop = 0};
        Share share = {track_share, &design, buf[2], NULL, &state, &out, 0, (size_t)n, &batch, PPSFDA_CALL_DONE};
        ok = run_watched(&share, 1, &batch);  /* in a worker thread: a signal handler that raises stops it */
        code = share.code;
    }
    for (int k = 0; k < N_TRACK; ++k)
        if (held[k]) PyBuffer_Release(&view[k]);
    if (!ok) return NULL;
    if (code < 0) return refuse_call(code);
    Py_RETURN_NONE;
}

/* an ASCII text of len characters as a str */
static PyObject *ascii_text(const char *text, Py_ssize_t len)
{
    PyObject *out = PyUnicode_New(len, 127);
    if (out != NULL) memcpy(PyUnicode_1BYTE_DATA(out), text, (size_t)len);
    return out;
}

/* repr of x[0 .. width - 1] as a list (width 0: of x[0] alone) into line at *at */
static int row_text(const double *x, Py_ssize_t width, char *line, Py_ssize_t *at)
{
    if (width > 0) line[(*at)++] = '[';
    for (Py_ssize_t c = 0; c < (width > 0 ? width : 1); ++c) {
        if (c > 0) {
            line[(*at)++] = ',';
            line[(*at)++] = ' ';
        }
        int n = float_repr(x[c], line + *at);
        if (n < 0) return 0;
        *at += n;
    }
    if (width > 0) line[(*at)++] = ']';
    return 1;
}

static PyObject *float_texts(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *values;
    Py_ssize_t width, group;
    if (!PyArg_ParseTuple(args, "Onn:float_texts", &values, &width, &group)) return NULL;
    Py_buffer view;
    if (PyObject_GetBuffer(values, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return NULL;
    PyObject *out = NULL;
    Py_ssize_t count = view.len / (Py_ssize_t)sizeof(double), row = width > 0 ? width : 1;
    Py_ssize_t rows = group > 0 ? group : 1;
    /* doubles a text: at most count (so that the line below fits; any, without values),
     * or -1 when the product would overflow or exceed count */
    Py_ssize_t per = count == 0 ? 1 : (rows <= count / row ? row * rows : -1);
    if (view.itemsize != sizeof(double) || view.format == NULL || strcmp(view.format, "d") != 0) {
        PyErr_SetString(PyExc_ValueError, "float_texts: values must be float64");
    } else if (width < 0 || group < 0 || (width == 0 && group > 0) || per < 0 || count % per != 0) {
        PyErr_Format(PyExc_ValueError, "float_texts: %zd values are not texts of group %zd rows of width %zd",
                     count, group, width);
    } else {
        const double *x = view.buf;
        char *line = PyMem_Malloc((size_t)(per * (FLOAT_REPR_CHARS + 4) + 2));
        out = line != NULL ? PyList_New(count / per) : PyErr_NoMemory();
        for (Py_ssize_t k = 0; out != NULL && k < count / per; ++k) {
            Py_ssize_t at = 0;
            int ok = 1;
            if (group > 0) line[at++] = '[';
            for (Py_ssize_t r = 0; ok && r < rows; ++r) {
                if (r > 0) {
                    line[at++] = ',';
                    line[at++] = ' ';
                }
                ok = row_text(x + k * per + r * row, width, line, &at);
            }
            if (group > 0) line[at++] = ']';
            PyObject *text = ok ? ascii_text(line, at) : NULL;
            if (text == NULL) {
                Py_CLEAR(out);
                break;
            }
            PyList_SET_ITEM(out, k, text);
        }
        PyMem_Free(line);
    }
    PyBuffer_Release(&view);
    return out;
}

static PyObject *repr_by_integers(PyObject *self, PyObject *arg)
{
    (void)self;
    double x = PyFloat_AsDouble(arg);
    if (x == -1.0 && PyErr_Occurred()) return NULL;
    char text[FLOAT_REPR_CHARS];
    int n = float_repr_fast(x, text);
    if (n == 0) Py_RETURN_NONE;
    return ascii_text(text, n);
}

static PyMethodDef methods[] = {
    {"float_texts", float_texts, METH_VARARGS,
     "float_texts(values, width, group)\n\n"
     "The texts of repr, as a list of str (src/fastmodes/float_repr.c), of the doubles of values\n"
     "(float64, C-contiguous) taken as a (-1,) array (width 0, group 0), a (-1, width) one\n"
     "(group 0) or a (-1, group, width) one: repr of each value, or of each row's tolist()."},
    {"repr_by_integers", repr_by_integers, METH_O,
     "repr_by_integers(x)\n\n"
     "repr(x) when float_repr.c decides it by integers, else None (left to CPython's dtoa)."},
    {"isa", isa, METH_NOARGS,
     "isa()\n\n"
     "The instruction set (\"baseline\", \"avx2\", \"avx512\") the next call runs: the one the environment\n"
     "variable PPSFDA_ISA forces, or the best this build runs on this CPU; a one-line InputError when\n"
     "PPSFDA_ISA names none, or one that does not run here."},
    {"solve_inputs", solve_inputs, METH_VARARGS,
     "solve_inputs(A, w, z, d, actuated_t, cga, threads, first, inputs, roots, real, n_real, t, l, B, rotation,\n"
     "             position, residual,\n"
     "             residual_raw, status, path)\n\n"
     "libppsfda's ppsfda_solve_inputs on the rows first .. n - 1 of inputs (n, 3) of one design (A, w, z (3, 3),\n"
     "d (3,)), split over `threads` threads, the GIL released (rows before first are context:\n"
     "the earlier rows of first's block of PPSFDA_BLOCK_ROWS, not written): roots (n, 8) complex128, real (n, 8) int8, n_real (n,)\n"
     "intc, t, l (n, 8, 3), B, rotation (n, 8, 3, 3), position (n, 8, 3), residual, residual_raw (n, 8)\n"
     "float64, status (n,) intc, path (n,) int8 out; any\n"
     "output but status may be None (not written)."},
    {"solve_rows", solve_rows, METH_VARARGS,
     "solve_rows(P, u, d, cga, roots, real, travels, residual, residual_raw, status, path)\n\n"
     "libppsfda's ppsfda_solve_rows on n rows: P, u (n, 3, 3) and d (n, 3) float64 in; roots (n, 8)\n"
     "complex128, real (n, 8) int8, travels (n, 8, 3), residual and residual_raw (n, 8) float64,\n"
     "status (n,) intc and path (n,) int8 out (C-contiguous, writable)."},
    {"track_start", track_start, METH_VARARGS,
     "track_start(A, w, z, d, actuated_t, cga, start, passive)\n\n"
     "libppsfda's ppsfda_track_start: the radius (float) of the proved enclosure of the zero near the\n"
     "passive travels (3,) at the inputs start (3,) of one design, or None when Krawczyk's test fails."},
    {"track_inputs", track_inputs, METH_VARARGS,
     "track_inputs(A, w, z, d, actuated_t, cga, start, passive, radius, inputs, status, substeps, s,\n"
     "             passive_out, radius_out, t, l, B, residual)\n\n"
     "libppsfda's ppsfda_track_inputs, the GIL released: from the state (start, passive (3,), radius),\n"
     "row r of inputs (n, 3) is the certified step from row r - 1 (the start for r = 0).  Out: status,\n"
     "substeps (n,) intc, s, radius_out, residual (n,), passive_out, t, l (n, 3), B (n, 3, 3) float64."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_fastmodes",
                                    "Compiled assembly modes: the CPython binding of libppsfda.", -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__fastmodes(void) { return PyModule_Create(&module); }
