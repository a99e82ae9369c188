/* Compiled step of the sliding-mode controller (controllers/smc/controller.py,
   SlidingModeController.step and _thrust), for the 40 Hz loop (issue 11).

   The step the controller takes after its first one, when the weight is off the wheels and
   qbar + thrust + nozzle angle is finite: the Python step's unchecked branch, transcribed
   operation for operation and in the same order (Python's max(a, b) keeps a unless b > a,
   min(a, b) keeps a unless b < a, math.degrees multiplies by 180/pi), so the same bits: IEEE
   double arithmetic, no fast-math, no FMA contraction (setup.py: -ffp-contract=off); tanh, sin
   and cos are the C library's, as Python's math functions are. The Python step stays the
   reference and the checked path (the first step, non-finite inputs): the controller moves
   its state in and out of the kernel (state()/set_state()) when it changes paths.
   tests/unit/test_smc_kernel.py checks the two paths bit for bit.

   Smc(params..., model..., constants...) -- see SlidingModeController._make_kernel for the order
   .step(dt, vt_fps, gamma_deg, hdot_fps, hdot_d_fps, flare, qbar_psf, alpha_deg, q_dps,
         thrust_lbs, elevator_deg, tvc_deg, vc_kts, speed_cmd_kts)
       -> (dcm, thrust_c_lbs, telemetry dict), or None (nothing changed) where
          max(qbar, 1) + max(thrust, 0) + tvc_deg is not finite or an argument is not a float
   .state() -> the 12 state values (None: no value yet), .set_state(tuple) */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#define KERNEL_VERSION 1
#define N_STATE 12

enum { PREV_HDOT, PREV_HDOT_D, PREV_GAMMA, PREV_VT, RATE_HDOT, RATE_HDOT_D, RATE_GAMMA, RATE_VT,
       HDDOT_C, GAMMA_C, ALPHA_C, F0 };

typedef struct {
    PyObject_HEAD
    /* parameters (SmcParams) */
    double lam_h, delta_h, eps_h, lam_g, delta_g, eps_g, lam_a, delta_a, eps_a;
    double alpha_min, alpha_max, hddot_max, gamma_max, speed_delta_kts, speed_eps, drag_tau;
    double flare_gain;
    int flare_retard;
    /* the design model */
    double area, mass, cl_alpha, chord, iyy, cm0, cm_alpha, cm_q, cm_de, arm, z_e;
    /* constants of controller.py */
    double deg, rad_to_deg, kt_to_fps, diff_tau, limit_deg;
    /* state; has[i] == 0 stands for None */
    double s[N_STATE];
    int has[N_STATE];
} Smc;

static PyObject *KEYS[9]; /* the telemetry keys, in the Python dict's order */
static const char *KEY_NAMES[9] = {"on_ground",    "s_hdot_fps2", "s_gamma_dps",
                                   "s_alpha_dps",  "hddot_c_fps2", "gamma_c_deg",
                                   "alpha_c_deg",  "dcm",          "thrust_c_lbs"};

static inline double py_max(double a, double b) { return b > a ? b : a; }
static inline double py_min(double a, double b) { return b < a ? b : a; }

/* SlidingModeController._thrust */
static double thrust_law(Smc *S, double vt, double thrust, double dt, double vt_fps,
                         double alpha_deg, double vc, double speed_cmd)
{
    const double ratio = vt / py_max(vc * S->kt_to_fps, 1.0);
    const double s_v = (vc - speed_cmd) * S->kt_to_fps * ratio;
    const double value = vt_fps;
    if (S->has[PREV_VT])
        S->s[RATE_VT] += (dt / (S->diff_tau + dt)) * ((value - S->s[PREV_VT]) / dt - S->s[RATE_VT]);
    S->s[PREV_VT] = value;
    S->has[PREV_VT] = 1;
    const double vdot = S->s[RATE_VT];
    const double cos_a = py_max(cos(alpha_deg * S->deg), 0.5);
    const double f0_now = thrust - S->mass * vdot / cos_a;
    if (!S->has[F0]) {
        S->s[F0] = thrust;
        S->has[F0] = 1;
    }
    S->s[F0] += (dt / (S->drag_tau + dt)) * (f0_now - S->s[F0]);
    const double vdot_des = -S->speed_eps * tanh(s_v / (S->speed_delta_kts * S->kt_to_fps));
    return py_max(0.0, S->s[F0] + S->mass * vdot_des / cos_a);
}

static PyObject *Smc_step(Smc *S, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 14) {
        PyErr_Format(PyExc_TypeError, "step() takes 14 arguments (%zd given)", nargs);
        return NULL;
    }
    double x[14];
    for (int i = 0; i < 14; i++) {
        if (i == 5) continue; /* flare: a truth value */
        if (!PyFloat_Check(args[i])) Py_RETURN_NONE;
        x[i] = PyFloat_AS_DOUBLE(args[i]);
    }
    const int flare = PyObject_IsTrue(args[5]);
    if (flare < 0) return NULL;
    const double dt = x[0], vt_fps = x[1], gamma = x[2], hdot = x[3], hdot_d = x[4];
    const double qbar_psf = x[6], alpha = x[7], q_dps = x[8], thrust_lbs = x[9];
    const double elevator = x[10], tvc_deg = x[11], vc = x[12], speed_cmd = x[13];
    const double qbar = py_max(qbar_psf, 1.0);
    const double thrust = py_max(thrust_lbs, 0.0);
    if (!isfinite(qbar + thrust + tvc_deg)) Py_RETURN_NONE; /* the checked path's case */
    const double vt = py_max(vt_fps, 50.0);
    const double area = S->area, chord = S->chord;
    const double z_alpha = qbar * area * S->cl_alpha / (S->mass * vt);
    const double qsc = qbar * area * chord;
    /* where Python would raise ZeroDivisionError: its path, which does */
    if (dt == 0.0 || z_alpha == 0.0 || qsc == 0.0) Py_RETURN_NONE;
    double *s = S->s;
    int *has = S->has;

    const double cos_g = py_max(cos(gamma * S->deg), 0.5);
    const double k_diff = dt / (S->diff_tau + dt);
    if (has[PREV_HDOT]) s[RATE_HDOT] += k_diff * ((hdot - s[PREV_HDOT]) / dt - s[RATE_HDOT]);
    if (has[PREV_HDOT_D])
        s[RATE_HDOT_D] += k_diff * ((hdot_d - s[PREV_HDOT_D]) / dt - s[RATE_HDOT_D]);
    if (has[PREV_GAMMA]) s[RATE_GAMMA] += k_diff * ((gamma - s[PREV_GAMMA]) / dt - s[RATE_GAMMA]);
    s[PREV_HDOT] = hdot;
    s[PREV_HDOT_D] = hdot_d;
    s[PREV_GAMMA] = gamma;
    has[PREV_HDOT] = has[PREV_HDOT_D] = has[PREV_GAMMA] = 1;
    /* 1. hdot surface -> vertical-jerk command -> gamma command */
    const double lam_h = S->lam_h * (flare ? S->flare_gain : 1.0);
    const double eps_h = S->eps_h * (flare ? S->flare_gain : 1.0);
    const double e_h = hdot - hdot_d;
    const double hddot = s[RATE_HDOT];
    const double hddot_d = s[RATE_HDOT_D];
    const double s_h = (hddot - hddot_d) + lam_h * e_h;
    double jerk_c = -lam_h * (hddot - hddot_d) - eps_h * tanh(s_h / S->delta_h);
    double hddot_c = s[HDDOT_C] + jerk_c * dt;
    if (fabs(hddot_c) > S->hddot_max) {
        hddot_c = copysign(S->hddot_max, hddot_c);
        jerk_c = 0.0;
    }
    s[HDDOT_C] = hddot_c;
    has[HDDOT_C] = 1;
    double gamma_c_dot = (hddot_c / (vt * cos_g)) * S->rad_to_deg;
    double gamma_c_ddot = (jerk_c / (vt * cos_g)) * S->rad_to_deg;
    if (!has[GAMMA_C]) {
        s[GAMMA_C] = gamma;
        has[GAMMA_C] = 1;
    }
    double gamma_c = s[GAMMA_C] + gamma_c_dot * dt;
    if (fabs(gamma_c) > S->gamma_max) {
        gamma_c = copysign(S->gamma_max, gamma_c);
        gamma_c_dot = gamma_c_ddot = 0.0;
    }
    s[GAMMA_C] = gamma_c;
    /* 2. gamma surface -> alpha command */
    const double gamma_dot = s[RATE_GAMMA];
    const double de_g = gamma_dot - gamma_c_dot;
    const double s_g = de_g + S->lam_g * (gamma - gamma_c);
    double alpha_c_dot =
        (gamma_c_ddot - S->lam_g * de_g - S->eps_g * tanh(s_g / S->delta_g)) / z_alpha;
    if (!has[ALPHA_C]) {
        s[ALPHA_C] = alpha;
        has[ALPHA_C] = 1;
    }
    double alpha_c = s[ALPHA_C] + alpha_c_dot * dt;
    if (!(S->alpha_min <= alpha_c && alpha_c <= S->alpha_max)) {
        alpha_c = py_max(S->alpha_min, py_min(S->alpha_max, alpha_c));
        alpha_c_dot = 0.0;
    }
    s[ALPHA_C] = alpha_c;
    /* 3. alpha surface -> pitching moment */
    const double alpha_dot = q_dps - gamma_dot;
    const double de_a = alpha_dot - alpha_c_dot;
    const double s_a = de_a + S->lam_a * (alpha - alpha_c);
    const double alpha_ddot = -S->lam_a * de_a - S->eps_a * tanh(s_a / S->delta_a);
    const double cm_req = S->iyy * alpha_ddot * S->deg / qsc;
    const double q_hat = q_dps * S->deg * chord / (2.0 * vt);
    const double cm_aero = S->cm0 + S->cm_alpha * alpha * S->deg + S->cm_q * q_hat;
    const double tvc = tvc_deg * S->deg;
    /* tvc_pitch_moment_unchecked and pitch_effectiveness_pair (effectiveness.py) */
    const double m_tvc = -thrust * S->arm * sin(tvc) + thrust * S->z_e * cos(tvc);
    const double b0 = S->cm_de;
    const double b1 = -thrust * (S->arm * cos(tvc) + S->z_e * sin(tvc)) / (qbar * area * chord);
    const double cm_ctrl_now = S->cm_de * elevator * S->deg + m_tvc / qsc;
    const double cm_lin_now = b0 * elevator * S->deg + b1 * tvc_deg * S->deg;
    const double cm_max = (fabs(b0) + fabs(b1)) * S->limit_deg * S->deg;
    const double v =
        py_max(-cm_max, py_min(cm_max, cm_lin_now + (cm_req - cm_aero) - cm_ctrl_now));
    const double dcm = v - cm_lin_now;
    /* F: speed surface -> thrust */
    double thrust_c = thrust_law(S, vt, thrust, dt, vt_fps, alpha, vc, speed_cmd);
    if (flare && S->flare_retard) thrust_c = 0.0;

    const double vals[8] = {s_h, s_g, s_a, hddot_c, gamma_c, alpha_c, dcm, thrust_c};
    PyObject *tel = PyDict_New();
    if (tel == NULL) return NULL;
    if (PyDict_SetItem(tel, KEYS[0], Py_False) < 0) goto fail;
    for (int i = 0; i < 8; i++) {
        PyObject *f = PyFloat_FromDouble(vals[i]);
        if (f == NULL) goto fail;
        const int rc = PyDict_SetItem(tel, KEYS[i + 1], f);
        Py_DECREF(f);
        if (rc < 0) goto fail;
    }
    return Py_BuildValue("(ddN)", dcm, thrust_c, tel);
fail:
    Py_DECREF(tel);
    return NULL;
}

static PyObject *Smc_state(Smc *S, PyObject *unused)
{
    (void)unused;
    PyObject *t = PyTuple_New(N_STATE);
    if (t == NULL) return NULL;
    for (int i = 0; i < N_STATE; i++) {
        PyObject *v = S->has[i] ? PyFloat_FromDouble(S->s[i]) : Py_NewRef(Py_None);
        if (v == NULL) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, i, v);
    }
    return t;
}

static PyObject *Smc_set_state(Smc *S, PyObject *arg)
{
    if (!PyTuple_Check(arg) || PyTuple_GET_SIZE(arg) != N_STATE) {
        PyErr_Format(PyExc_TypeError, "set_state() takes a tuple of %d values", N_STATE);
        return NULL;
    }
    double s[N_STATE];
    int has[N_STATE];
    for (int i = 0; i < N_STATE; i++) {
        PyObject *v = PyTuple_GET_ITEM(arg, i);
        has[i] = v != Py_None;
        s[i] = 0.0;
        if (has[i]) {
            s[i] = PyFloat_AsDouble(v);
            if (s[i] == -1.0 && PyErr_Occurred()) return NULL;
        }
    }
    memcpy(S->s, s, sizeof s);
    memcpy(S->has, has, sizeof has);
    Py_RETURN_NONE;
}

static int Smc_init(Smc *S, PyObject *args, PyObject *kwds)
{
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Smc() takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "dddddddddddddddddpdddddddddddddddd", &S->lam_h, &S->delta_h,
                          &S->eps_h, &S->lam_g, &S->delta_g, &S->eps_g, &S->lam_a, &S->delta_a,
                          &S->eps_a, &S->alpha_min, &S->alpha_max, &S->hddot_max, &S->gamma_max,
                          &S->speed_delta_kts, &S->speed_eps, &S->drag_tau, &S->flare_gain,
                          &S->flare_retard, &S->area, &S->mass, &S->cl_alpha, &S->chord, &S->iyy,
                          &S->cm0, &S->cm_alpha, &S->cm_q, &S->cm_de, &S->arm, &S->z_e, &S->deg,
                          &S->rad_to_deg, &S->kt_to_fps, &S->diff_tau, &S->limit_deg))
        return -1;
    for (int i = 0; i < N_STATE; i++) {
        S->s[i] = 0.0;
        S->has[i] = 0;
    }
    S->has[RATE_HDOT] = S->has[RATE_HDOT_D] = S->has[RATE_GAMMA] = S->has[RATE_VT] = 1;
    S->has[HDDOT_C] = 1;
    return 0;
}

static PyMethodDef Smc_methods[] = {
    {"step", (PyCFunction)(void (*)(void))Smc_step, METH_FASTCALL,
     "step(dt, vt, gamma, hdot, hdot_d, flare, qbar, alpha, q, thrust, elevator, tvc, vc, "
     "speed_cmd) -> (dcm, thrust_c_lbs, telemetry) or None"},
    {"state", (PyCFunction)Smc_state, METH_NOARGS, "the 12 state values (None: none yet)"},
    {"set_state", (PyCFunction)Smc_set_state, METH_O, "set the 12 state values"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject SmcType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland.controllers.smc._smc.Smc",
    .tp_doc = "The sliding-mode controller's unchecked step",
    .tp_basicsize = sizeof(Smc),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Smc_init,
    .tp_methods = Smc_methods,
};

static struct PyModuleDef smc_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_smc",
    .m_doc = "Compiled sliding-mode controller step (controllers/smc/_smc.c)",
    .m_size = -1,
};

PyMODINIT_FUNC PyInit__smc(void)
{
    for (int i = 0; i < 9; i++) {
        if (KEYS[i] == NULL && (KEYS[i] = PyUnicode_InternFromString(KEY_NAMES[i])) == NULL)
            return NULL;
    }
    if (PyType_Ready(&SmcType) < 0) return NULL;
    PyObject *mod = PyModule_Create(&smc_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddObjectRef(mod, "Smc", (PyObject *)&SmcType) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
