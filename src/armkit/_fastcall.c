/* armkit._fastcall: call a compiled kernel of armkit on one configuration, in one step from
   Python (see armkit/_dispatch.py).

   A Kernel is made from a loader (a Python callable) and optionally a fallback (a callable
   with the same contract: armkit._dispatch.PythonKernel). On its first call the Kernel
   binds: the loader returns (cfunc, inputs, out), the numba cfunc (compiled on first use),
   the lengths of its inputs and the shape of its result (-1 stands for n, the robot's
   number of joints, -2 for n + 1): armkit._kernels.entry. Calling it with the packed robot
   and the inputs returns a new result, or None when an input is not what the entry says
   (then the caller takes its general path, which says what is wrong), or when the kernel
   refuses it or gives a non-finite result.

   Binding reads the cfunc's signature from numba's CFunc._sig, a private attribute
   (tests/test_fast.py fails when numba changes it). When binding fails with an Exception
   (the loader returns something else, the signature is not SIGNATURE, numba changed), the
   Kernel warns once (RuntimeWarning) and hands this and every later call to the fallback,
   or returns None without one: never an exception for a call that the general path can
   answer. Two threads binding at once (the loader releases the GIL while numba compiles)
   keep the first cfunc and release the second.

   Nothing a caller passes can crash the process: the only function pointer called is the
   address of a numba cfunc of exactly SIGNATURE (checked by its type and signature), every
   array is checked (exact ndarray, float64 in native byte order, C-contiguous, aligned, its
   length), the kernel
   gets every array with its real rows and columns and checks them against the robot, and
   unused input slots point at an empty array of 0 rows. The GIL is held throughout. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#define MAX_INPUTS 3
#define MAX_DIMS 4
#define MAX_JOINTS 1024
#define MAX_FIXED 64

static const char SIGNATURE[] =
    "(float64*, int64, int64, float64*, int64, int64, float64*, int64, int64, "
    "float64*, int64, int64, float64*, int64, int64) -> int64";

typedef long long (*kernel_t)(double *, long long, long long, double *, long long, long long,
                              double *, long long, long long, double *, long long, long long,
                              double *, long long, long long);

typedef struct {
    PyObject_HEAD
    kernel_t fn;
    PyObject *loader;
    PyObject *cfunc;
    PyObject *fallback; /* called instead once binding has failed (may be NULL) */
    int failed;         /* binding failed: every call goes to the fallback */
    int n_inputs;
    long in_len[MAX_INPUTS];
    int out_ndim;
    long out_dims[MAX_DIMS];
} Kernel;

static PyObject *cfunc_type = NULL; /* numba.core.ccallback.CFunc */
static PyArray_Descr *float64 = NULL; /* the result type of a scalar (borrowed for life) */
static double empty_slot[1] = {0.0};

static int spec(PyObject *seq, long *dst, int max, int allow_n1, const char *what) {
    PyObject *t = PySequence_Fast(seq, what);
    if (t == NULL) return -1;
    Py_ssize_t k = PySequence_Fast_GET_SIZE(t);
    if (k > max) {
        PyErr_Format(PyExc_ValueError, "%s: at most %d entries", what, max);
        Py_DECREF(t);
        return -1;
    }
    for (Py_ssize_t i = 0; i < k; i++) {
        long v = PyLong_AsLong(PySequence_Fast_GET_ITEM(t, i));
        if (v == -1 && PyErr_Occurred()) { Py_DECREF(t); return -1; }
        if (!(v == -1 || (allow_n1 && v == -2) || (v >= 1 && v <= MAX_FIXED))) {
            PyErr_Format(PyExc_ValueError, "%s: entries are -1 (n)%s or 1..%d; got %ld", what,
                         allow_n1 ? ", -2 (n + 1)" : "", MAX_FIXED, v);
            Py_DECREF(t);
            return -1;
        }
        dst[i] = v;
    }
    Py_DECREF(t);
    return (int)k;
}

static PyObject *Kernel_new(PyTypeObject *type, PyObject *args, PyObject *kwds) {
    static char *names[] = {"loader", "fallback", NULL};
    PyObject *loader, *fallback = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O|O", names, &loader, &fallback))
        return NULL;
    if (!PyCallable_Check(loader) || (fallback != Py_None && !PyCallable_Check(fallback))) {
        PyErr_SetString(PyExc_TypeError, "Kernel: loader and fallback must be callable");
        return NULL;
    }
    Kernel *self = (Kernel *)type->tp_alloc(type, 0);
    if (self == NULL) return NULL;
    Py_INCREF(loader);
    self->loader = loader;
    if (fallback != Py_None) {
        Py_INCREF(fallback);
        self->fallback = fallback;
    }
    return (PyObject *)self;
}

static void Kernel_dealloc(Kernel *self) {
    Py_XDECREF(self->loader);
    Py_XDECREF(self->cfunc);
    Py_XDECREF(self->fallback);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* The address of cf if it is a numba CFunc of exactly SIGNATURE, else NULL with an
   exception set. */
static void *cfunc_address(PyObject *cf) {
    if (cfunc_type == NULL) {
        PyObject *mod = PyImport_ImportModule("numba.core.ccallback");
        if (mod == NULL) return NULL;
        cfunc_type = PyObject_GetAttrString(mod, "CFunc");
        Py_DECREF(mod);
        if (cfunc_type == NULL) return NULL;
    }
    if ((PyObject *)Py_TYPE(cf) != cfunc_type) {
        PyErr_SetString(PyExc_TypeError, "Kernel: the loader must give a numba cfunc");
        return NULL;
    }
    PyObject *sig = PyObject_GetAttrString(cf, "_sig");
    PyObject *text = sig ? PyObject_Str(sig) : NULL;
    Py_XDECREF(sig);
    const char *s = text ? PyUnicode_AsUTF8(text) : NULL;
    if (s == NULL || strcmp(s, SIGNATURE) != 0) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_TypeError, "Kernel: the cfunc's signature must be %s; got %s",
                         SIGNATURE, s ? s : "?");
        Py_XDECREF(text);
        return NULL;
    }
    Py_DECREF(text);
    PyObject *addr = PyObject_GetAttrString(cf, "address");
    void *p = addr ? PyLong_AsVoidPtr(addr) : NULL;
    Py_XDECREF(addr);
    if (p == NULL && !PyErr_Occurred())
        PyErr_SetString(PyExc_TypeError, "Kernel: the cfunc has no address");
    return p;
}

/* Get (cfunc, inputs, out) from the loader and check it. 0 on success, -1 with an
   exception set. The Kernel is changed only at the end, in one step under the GIL: a
   thread that finds it bound by another meanwhile keeps the other's. */
static int bind(Kernel *self) {
    PyObject *got = PyObject_CallNoArgs(self->loader);
    if (got == NULL) return -1;
    if (!PyTuple_Check(got) || PyTuple_GET_SIZE(got) != 3) {
        PyErr_SetString(PyExc_TypeError, "Kernel: the loader must give (cfunc, inputs, out)");
        Py_DECREF(got);
        return -1;
    }
    long in_len[MAX_INPUTS], out_dims[MAX_DIMS];
    PyObject *cf = PyTuple_GET_ITEM(got, 0);
    int n_inputs = spec(PyTuple_GET_ITEM(got, 1), in_len, MAX_INPUTS, 0, "Kernel inputs");
    int out_ndim = n_inputs < 0 ? -1 : spec(PyTuple_GET_ITEM(got, 2), out_dims, MAX_DIMS, 1,
                                            "Kernel out");
    void *p = out_ndim < 0 ? NULL : cfunc_address(cf);
    if (p == NULL) {
        Py_DECREF(got);
        return -1;
    }
    if (self->fn == NULL) {
        Py_INCREF(cf);
        self->cfunc = cf; /* keeps the compiled code alive */
        self->n_inputs = n_inputs;
        memcpy(self->in_len, in_len, sizeof(in_len));
        self->out_ndim = out_ndim;
        memcpy(self->out_dims, out_dims, sizeof(out_dims));
        self->fn = (kernel_t)p;
    }
    Py_DECREF(got);
    return 0;
}

/* bind, or on an Exception: warn once and mark the Kernel failed (0); -1 for anything
   else (KeyboardInterrupt while numba compiles goes on). */
static int bind_or_fail(Kernel *self) {
    if (bind(self) == 0) return 0;
    if (!PyErr_ExceptionMatches(PyExc_Exception)) return -1;
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    self->failed = 1;
    int warned = PyErr_WarnFormat(PyExc_RuntimeWarning, 1,
                                  "armkit: the C caller could not bind a kernel (%S); single "
                                  "calls take the Python caller instead", value);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
    return warned < 0 ? -1 : 0; /* (warnings turned into errors raise) */
}

/* A float64, C-contiguous, aligned ndarray in the machine's byte order (exactly an
   ndarray, not a subclass) of ndim dimensions. A byte-swapped array ('>f8' on this
   machine) has the type NPY_DOUBLE too, but its bytes would be read as other numbers. */
static PyArrayObject *plain_array(PyObject *o, int ndim) {
    if (Py_TYPE(o) != &PyArray_Type) return NULL;
    PyArrayObject *a = (PyArrayObject *)o;
    if (PyArray_NDIM(a) != ndim || PyArray_TYPE(a) != NPY_DOUBLE) return NULL;
    if (!PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a)) return NULL;
    if (!PyArray_ISNOTSWAPPED(a)) return NULL;
    return a;
}

static int all_finite(const double *x, npy_intp k) {
    for (npy_intp i = 0; i < k; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

static PyObject *Kernel_call(Kernel *self, PyObject *args, PyObject *kwds) {
    if (self->failed) {
        if (self->fallback == NULL) Py_RETURN_NONE;
        return PyObject_Call(self->fallback, args, kwds);
    }
    if (self->fn == NULL) {
        if (bind_or_fail(self) < 0) return NULL;
        if (self->failed) return Kernel_call(self, args, kwds);
    }
    if (kwds != NULL && PyDict_GET_SIZE(kwds) != 0) Py_RETURN_NONE;
    Py_ssize_t nargs = PyTuple_GET_SIZE(args);
    if (nargs != 1 + self->n_inputs) Py_RETURN_NONE;
    PyArrayObject *model = plain_array(PyTuple_GET_ITEM(args, 0), 2);
    if (model == NULL) Py_RETURN_NONE;
    npy_intp rows = PyArray_DIM(model, 0), cols = PyArray_DIM(model, 1);
    npy_intp n = rows - 1;
    if (n < 1 || n > MAX_JOINTS) Py_RETURN_NONE;
    double *in[MAX_INPUTS] = {empty_slot, empty_slot, empty_slot};
    long long in_rows[MAX_INPUTS] = {0, 0, 0}, in_cols[MAX_INPUTS] = {0, 0, 0};
    for (int i = 0; i < self->n_inputs; i++) {
        PyArrayObject *x = plain_array(PyTuple_GET_ITEM(args, 1 + i), 1);
        npy_intp want = self->in_len[i] == -1 ? n : self->in_len[i];
        if (x == NULL || PyArray_DIM(x, 0) != want) Py_RETURN_NONE;
        if (!all_finite((const double *)PyArray_DATA(x), want)) Py_RETURN_NONE;
        in[i] = (double *)PyArray_DATA(x);
        in_rows[i] = 1;
        in_cols[i] = want;
    }
    npy_intp dims[MAX_DIMS];
    npy_intp size = 1;
    for (int d = 0; d < self->out_ndim; d++) {
        long v = self->out_dims[d];
        dims[d] = v == -1 ? n : (v == -2 ? n + 1 : v);
        size *= dims[d];
    }
    double scalar = 0.0;
    PyObject *out = NULL;
    double *data = &scalar;
    if (self->out_ndim > 0) {
        out = PyArray_EMPTY(self->out_ndim, dims, NPY_DOUBLE, 0);
        if (out == NULL) return NULL;
        data = (double *)PyArray_DATA((PyArrayObject *)out);
    }
    long long status = self->fn((double *)PyArray_DATA(model), rows, cols, in[0], in_rows[0],
                                in_cols[0], in[1], in_rows[1], in_cols[1], in[2], in_rows[2],
                                in_cols[2], data, 1, size);
    if (status != 0 || !all_finite(data, size)) {
        Py_XDECREF(out);
        Py_RETURN_NONE;
    }
    if (out == NULL) return PyArray_Scalar(&scalar, float64, NULL); /* (borrows the type) */
    return out;
}

static PyObject *Kernel_bound(Kernel *self, void *closure) {
    return PyBool_FromLong(self->fn != NULL);
}

static PyObject *Kernel_failed(Kernel *self, void *closure) {
    return PyBool_FromLong(self->failed);
}

static PyGetSetDef Kernel_getset[] = {
    {"bound", (getter)Kernel_bound, NULL, "True once the cfunc is loaded", NULL},
    {"failed", (getter)Kernel_failed, NULL, "True when binding failed (the fallback answers)",
     NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "armkit._fastcall.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_dealloc = (destructor)Kernel_dealloc,
    .tp_call = (ternaryfunc)Kernel_call,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Kernel(loader, fallback=None): a compiled kernel called on one configuration.",
    .tp_new = Kernel_new,
    .tp_getset = Kernel_getset,
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_fastcall", NULL, -1, NULL};

PyMODINIT_FUNC PyInit__fastcall(void) {
    import_array();
    if (float64 == NULL && (float64 = PyArray_DescrFromType(NPY_DOUBLE)) == NULL) return NULL;
    if (PyType_Ready(&KernelType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "Kernel", (PyObject *)&KernelType) < 0) {
        Py_DECREF(&KernelType);
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddStringConstant(m, "SIGNATURE", SIGNATURE) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
