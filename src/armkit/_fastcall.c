/* Calls a compiled kernel of armkit with the data of float64 arrays, in one step from
   Python. See armkit/_fast.py. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

typedef long long (*kernel_t)(double *, double *, double *, double *, double *, long long);

/* A float64, C-contiguous, aligned, writable ndarray (exactly, not a subclass) of one
   dimension and length n, or NULL. */
static double *vector_data(PyObject *o, npy_intp n) {
    if (Py_TYPE(o) != &PyArray_Type) return NULL;
    PyArrayObject *a = (PyArrayObject *)o;
    if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != n || PyArray_TYPE(a) != NPY_DOUBLE)
        return NULL;
    if (!PyArray_ISCARRAY(a)) return NULL; /* C-contiguous, aligned, writable */
    return (double *)PyArray_DATA(a);
}

/* call(kernel, model, kind, a[, b[, c]]) -> a new result array, or None when an input
   does not fit or the kernel returns nonzero (the caller then takes its general path). */
static PyObject *call(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs < 4 || nargs > 6) Py_RETURN_NONE;
    kernel_t kernel = (kernel_t)PyLong_AsVoidPtr(args[0]);
    if (kernel == NULL) { PyErr_Clear(); Py_RETURN_NONE; }
    PyObject *m = args[1];
    if (Py_TYPE(m) != &PyArray_Type) Py_RETURN_NONE;
    PyArrayObject *ma = (PyArrayObject *)m;
    if (PyArray_NDIM(ma) != 1 || PyArray_TYPE(ma) != NPY_DOUBLE || !PyArray_ISCARRAY(ma))
        Py_RETURN_NONE;
    double *model = (double *)PyArray_DATA(ma);
    npy_intp size = PyArray_DIM(ma, 0);
    npy_intp n = (npy_intp)model[size - 1];
    long kind = PyLong_AsLong(args[2]);
    double *in[3] = {NULL, NULL, NULL};
    for (Py_ssize_t i = 3; i < nargs; i++) {
        in[i - 3] = vector_data(args[i], n);
        if (in[i - 3] == NULL) Py_RETURN_NONE;
    }
    npy_intp dims[3] = {n, n, n};
    int ndim = 1;
    if (kind == 1) ndim = 2;
    else if (kind == 2) ndim = 3;
    else if (kind == 3) { ndim = 2; dims[0] = 4; dims[1] = 4; }
    else if (kind == 4) { ndim = 2; dims[0] = 6; }
    PyObject *out = PyArray_EMPTY(ndim, dims, NPY_DOUBLE, 0);
    if (out == NULL) return NULL;
    long long status = kernel(model, (double *)PyArray_DATA((PyArrayObject *)out), in[0], in[1], in[2], (long long)n);
    if (status != 0) { Py_DECREF(out); Py_RETURN_NONE; }
    return out;
}

static PyMethodDef methods[] = {
    {"call", (PyCFunction)(void (*)(void))call, METH_FASTCALL, "call(kernel, model, kind, *inputs)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_fastcall", NULL, -1, methods};

PyMODINIT_FUNC PyInit__fastcall(void) {
    import_array();
    return PyModule_Create(&module);
}
