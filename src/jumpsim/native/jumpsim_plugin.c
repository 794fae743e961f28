/* jumpsim.body: the MuJoCo engine plugin of the jump model (capabilities actuator, passive, sensor).
 *
 * One instance drives the whole body:
 *   passive  - muscle-tendon lengths and moment arms from polynomials of the leg angles, tendon
 *              forces from the muscle state, their joint moments; passive joint moments; the
 *              exponential foot-ground springs. All go to qfrc_passive. Muscle force depends only on
 *              the state (q, L_CE, qpos), so it is known before the actuation stage.
 *   actuator - act_dot of the 26 muscles (2 states each: activation q and CE length L_CE), and
 *              actuator_force = the muscle's tendon force (reported; the muscle's actuator has a
 *              zero-gear transmission, its moments are applied in the passive stage).
 *   sensor   - per foot ground reaction force and centre of pressure, the 26 muscle forces, then the
 *              muscles' generalized force on every DOF (nv; the sum of their joint moments).
 * Plugin state: the tangential stretch (x, y) of each contact point's friction spring.
 * Scratch per mjData (plugin_data) holds only values recomputed in every forward pass.
 * The model data come from the builder: custom numerics "jumpsim_muscles", "jumpsim_paths", sites
 * named "contact_<side>_*", joints named as in gait2392 ("hip_flexion_r", ...).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "jumpsim_physics.h"

#define JS_NLEG 7   /* hip flexion, adduction, rotation, knee, ankle, subtalar, mtp */
#define JS_MAXPOW 9 /* highest monomial exponent + 1 */
#define JS_MUSCLE_RECORD 8

static const char* JS_LEG_JOINTS[JS_NLEG] = {"hip_flexion", "hip_adduction", "hip_rotation", "knee_angle",
                                             "ankle_angle", "subtalar_angle", "mtp_angle"};
static const char JS_SIDE_SUFFIX[2] = {'l', 'r'}; /* side 0 = left, 1 = right */

/* contact parameters (the order of js_contact), then the names of the contact sites */
static const char* JS_ATTRIBUTES[] = {"d0", "d1", "d2", "cz", "kp", "kv", "mu_static", "mu_kinetic",
                                      "v_transition", "contact_sites"};
#define JS_NATTR (sizeof(JS_ATTRIBUTES) / sizeof(JS_ATTRIBUTES[0]))
#define JS_NCONTACT_PARAMS (JS_NATTR - 1)

typedef struct {
  /* model-derived constants */
  int nmus;
  js_muscle* mus;
  int* group;
  int* side;
  double* offset;
  double* wrap;  /* hip flexion (rad) beyond which the path wraps: constant hip moment arm */
  int* act_id;  /* actuator id of muscle i */
  int* act_adr; /* address of (q, L_CE) in act */
  int leg_qadr[2][JS_NLEG];
  int leg_dadr[2][JS_NLEG];
  int ngroup;
  int* term_start;     /* ngroup + 1 */
  unsigned char* nvar; /* per term: number of angles with a nonzero exponent */
  unsigned char* var;  /* per term: those angles (JS_NLEG slots) */
  unsigned char* expo; /* per term: their exponents (JS_NLEG slots) */
  double* coef;
  js_contact contact;
  int ncon;
  int* con_site;
  int* con_body;
  int* con_side;
  int sensor_adr;
  /* scratch, recomputed in every passive stage */
  double* l_mtu;
  double* dl_dq; /* nmus x JS_NLEG */
  double* force;
  double* qfrc_muscle; /* nv: the muscles' part of qfrc_passive, for the sensor */
  double* con_fz;
  double* con_v; /* ncon x 2, tangential velocity */
  double* con_wrench; /* ncon x 6, force and moment about the body COM */
  int* con_first;     /* 1 for the first contact point of each body, else -1 */
  double grf[2][6];
} js_body;

static int js_numeric(const mjModel* m, const char* name, const double** data) {
  int id = mj_name2id(m, mjOBJ_NUMERIC, name);
  if (id < 0) return -1;
  *data = m->numeric_data + m->numeric_adr[id];
  return m->numeric_size[id];
}

static void js_free(js_body* b) {
  if (!b) return;
  free(b->mus); free(b->group); free(b->side); free(b->offset); free(b->wrap); free(b->act_id); free(b->act_adr);
  free(b->term_start); free(b->nvar); free(b->var); free(b->expo); free(b->coef); free(b->con_site); free(b->con_body);
  free(b->con_side); free(b->l_mtu); free(b->dl_dq); free(b->force); free(b->qfrc_muscle); free(b->con_fz); free(b->con_v); free(b->con_wrench); free(b->con_first);
  free(b);
}

/* Number of names in the space-separated contact_sites attribute (known at compile time). */
static int js_count_contacts(const mjModel* m, int instance) {
  const char* s = mj_getPluginConfig(m, instance, "contact_sites");
  int n = 0;
  for (int in_word = 0; s && *s; s++) {
    if (*s != ' ' && !in_word) n++;
    in_word = *s != ' ';
  }
  return n;
}

static int js_nmuscles(const mjModel* m, int instance) {
  int n = 0;
  for (int a = 0; a < m->nu; a++) n += m->actuator_plugin[a] == instance;
  return n;
}

/* Reads the model data into a new js_body, or reports what is missing and returns NULL. */
static js_body* js_create(const mjModel* m, int instance) {
  js_body* b = calloc(1, sizeof(js_body));
  const double* md;
  const double* pd;
  int msize = js_numeric(m, "jumpsim_muscles", &md);
  int psize = js_numeric(m, "jumpsim_paths", &pd);
  if (msize < 0 || msize % JS_MUSCLE_RECORD || psize < 1) {
    mju_warning("jumpsim.body: custom numerics jumpsim_muscles / jumpsim_paths missing or malformed");
    js_free(b);
    return NULL;
  }
  /* paths: [ngroup, per group: nterm, nterm x (7 exponents, coefficient)] */
  b->ngroup = (int)pd[0];
  b->term_start = calloc(b->ngroup + 1, sizeof(int));
  int pos = 1, nterm = 0;
  for (int g = 0; g < b->ngroup; g++) {
    b->term_start[g] = nterm;
    int n = (int)pd[pos];
    nterm += n;
    pos += 1 + n * (JS_NLEG + 1);
  }
  b->term_start[b->ngroup] = nterm;
  if (pos != psize) {
    mju_warning("jumpsim.body: jumpsim_paths has %d numbers, its header says %d", psize, pos);
    js_free(b);
    return NULL;
  }
  b->nvar = calloc(nterm, 1);
  b->var = calloc(nterm * JS_NLEG, 1);
  b->expo = calloc(nterm * JS_NLEG, 1);
  b->coef = calloc(nterm, sizeof(double));
  pos = 1;
  for (int g = 0, t = 0; g < b->ngroup; g++) {
    int n = (int)pd[pos++];
    for (int k = 0; k < n; k++, t++) {
      for (int j = 0; j < JS_NLEG; j++) {
        int e = (int)pd[pos++];
        if (e < 0 || e >= JS_MAXPOW) {
          mju_warning("jumpsim.body: path exponent %d out of range", e);
          js_free(b);
          return NULL;
        }
        if (e) {
          b->var[t * JS_NLEG + b->nvar[t]] = (unsigned char)j;
          b->expo[t * JS_NLEG + b->nvar[t]] = (unsigned char)e;
          b->nvar[t]++;
        }
      }
      b->coef[t] = pd[pos++];
    }
  }

  /* muscles: [group, side, F_max, pennation, L_opt, L_slack, offset, wrap] each; actuators in order */
  b->nmus = msize / JS_MUSCLE_RECORD;
  b->mus = calloc(b->nmus, sizeof(js_muscle));
  b->group = calloc(b->nmus, sizeof(int));
  b->side = calloc(b->nmus, sizeof(int));
  b->offset = calloc(b->nmus, sizeof(double));
  b->wrap = calloc(b->nmus, sizeof(double));
  b->act_id = calloc(b->nmus, sizeof(int));
  b->act_adr = calloc(b->nmus, sizeof(int));
  int imus = 0;
  for (int a = 0; a < m->nu; a++) {
    if (m->actuator_plugin[a] != instance) continue;
    if (imus == b->nmus || m->actuator_actnum[a] != 2) {
      mju_warning("jumpsim.body: actuators of the plugin must be %d muscles with actdim 2", b->nmus);
      js_free(b);
      return NULL;
    }
    b->act_id[imus] = a;
    b->act_adr[imus] = m->actuator_actadr[a];
    imus++;
  }
  if (imus != b->nmus) {
    mju_warning("jumpsim.body: %d muscle records but %d plugin actuators", b->nmus, imus);
    js_free(b);
    return NULL;
  }
  for (int i = 0; i < b->nmus; i++) {
    const double* r = md + JS_MUSCLE_RECORD * i;
    b->group[i] = (int)r[0];
    b->side[i] = (int)r[1];
    b->mus[i] = js_make_muscle(r + 2);
    b->offset[i] = r[6];
    b->wrap[i] = r[7];
    if (b->group[i] < 0 || b->group[i] >= b->ngroup || (b->side[i] != 0 && b->side[i] != 1)) {
      mju_warning("jumpsim.body: muscle %d has a bad group or side", i);
      js_free(b);
      return NULL;
    }
  }

  /* leg joints by gait2392 name */
  for (int s = 0; s < 2; s++) {
    for (int j = 0; j < JS_NLEG; j++) {
      char name[64];
      snprintf(name, sizeof(name), "%s_%c", JS_LEG_JOINTS[j], JS_SIDE_SUFFIX[s]);
      int id = mj_name2id(m, mjOBJ_JOINT, name);
      if (id < 0) {
        mju_warning("jumpsim.body: joint %s not found", name);
        js_free(b);
        return NULL;
      }
      b->leg_qadr[s][j] = m->jnt_qposadr[id];
      b->leg_dadr[s][j] = m->jnt_dofadr[id];
    }
  }

  /* contact points and parameters */
  double* cp = (double*)&b->contact;
  for (int k = 0; k < (int)JS_NCONTACT_PARAMS; k++) {
    const char* v = mj_getPluginConfig(m, instance, JS_ATTRIBUTES[k]);
    char* end = NULL;
    cp[k] = v ? strtod(v, &end) : 0.0;
    if (!v || end == v) {
      mju_warning("jumpsim.body: contact attribute %s missing or not a number", JS_ATTRIBUTES[k]);
      js_free(b);
      return NULL;
    }
  }
  b->ncon = js_count_contacts(m, instance);
  b->con_site = calloc(b->ncon, sizeof(int));
  b->con_body = calloc(b->ncon, sizeof(int));
  b->con_side = calloc(b->ncon, sizeof(int));
  const char* names = mj_getPluginConfig(m, instance, "contact_sites");
  for (int c = 0; c < b->ncon; c++) {
    char name[128];
    int len = 0;
    while (*names == ' ') names++;
    while (names[len] && names[len] != ' ' && len < 127) len++;
    memcpy(name, names, len);
    name[len] = 0;
    names += len;
    int id = mj_name2id(m, mjOBJ_SITE, name);
    if (id < 0 || strncmp(name, "contact_", 8) || (name[8] != 'l' && name[8] != 'r')) {
      mju_warning("jumpsim.body: contact site '%s' not found or not named contact_<l|r>_*", name);
      js_free(b);
      return NULL;
    }
    b->con_site[c] = id;
    b->con_body[c] = m->site_bodyid[id];
    b->con_side[c] = name[8] == 'r' ? 1 : 0;
  }
  b->sensor_adr = -1;
  for (int i = 0; i < m->nsensor; i++) {
    if (m->sensor_type[i] == mjSENS_PLUGIN && m->sensor_plugin[i] == instance) b->sensor_adr = m->sensor_adr[i];
  }

  b->l_mtu = calloc(b->nmus, sizeof(double));
  b->dl_dq = calloc(b->nmus * JS_NLEG, sizeof(double));
  b->force = calloc(b->nmus, sizeof(double));
  b->qfrc_muscle = calloc(m->nv, sizeof(double));
  b->con_fz = calloc(b->ncon, sizeof(double));
  b->con_v = calloc(2 * b->ncon, sizeof(double));
  b->con_wrench = calloc(6 * b->ncon, sizeof(double));
  b->con_first = calloc(b->ncon, sizeof(int));
  for (int c = 0; c < b->ncon; c++) {
    b->con_first[c] = 1;
    for (int k = 0; k < c; k++) {
      if (b->con_body[k] == b->con_body[c]) b->con_first[c] = -1;
    }
  }
  return b;
}

/* Muscle-tendon lengths and dL/dq of every muscle from its group's polynomial in the leg angles:
 * L = offset + sum_t c_t prod_i q_i^e_i. Each term's derivatives use prefix/suffix products of its
 * (at most 7) factors, so no division by an angle that may be zero. Beyond its wrap angle of hip
 * flexion q_w a path wraps over the bone: L = L(q_w) + dL/dq(q_w) (q - q_w), a constant moment arm. */
static void js_muscle_geometry(const js_body* b, const mjData* d) {
  double pw[2][JS_NLEG][JS_MAXPOW];
  for (int s = 0; s < 2; s++) {
    for (int j = 0; j < JS_NLEG; j++) {
      double x = d->qpos[b->leg_qadr[s][j]];
      pw[s][j][0] = 1.0;
      for (int e = 1; e < JS_MAXPOW; e++) pw[s][j][e] = pw[s][j][e - 1] * x;
    }
  }
  for (int i = 0; i < b->nmus; i++) {
    double p[JS_NLEG][JS_MAXPOW];
    memcpy(p, pw[b->side[i]], sizeof(p));
    double hip = p[0][1], past = hip - b->wrap[i];
    if (past > 0.0) {
      for (int e = 1; e < JS_MAXPOW; e++) p[0][e] = p[0][e - 1] * b->wrap[i];
    }
    double len = b->offset[i];
    double* dl = b->dl_dq + i * JS_NLEG;
    for (int j = 0; j < JS_NLEG; j++) dl[j] = 0.0;
    for (int t = b->term_start[b->group[i]]; t < b->term_start[b->group[i] + 1]; t++) {
      const int n = b->nvar[t];
      const unsigned char* v = b->var + t * JS_NLEG;
      const unsigned char* e = b->expo + t * JS_NLEG;
      double f[JS_NLEG], prefix[JS_NLEG + 1];
      prefix[0] = b->coef[t];
      for (int k = 0; k < n; k++) {
        f[k] = p[v[k]][e[k]];
        prefix[k + 1] = prefix[k] * f[k];
      }
      len += prefix[n];
      double suffix = 1.0;
      for (int k = n - 1; k >= 0; k--) {
        dl[v[k]] += prefix[k] * suffix * e[k] * p[v[k]][e[k] - 1];
        suffix *= f[k];
      }
    }
    if (past > 0.0) len += dl[0] * past;
    b->l_mtu[i] = len;
  }
}

static void js_passive_moments(const js_body* b, mjData* d) {
  const double deg = 180.0 / mjPI;
  for (int s = 0; s < 2; s++) {
    const double* q = d->qpos;
    const int* qa = b->leg_qadr[s];
    const int* da = b->leg_dadr[s];
    double tH = q[qa[0]] * deg, tK = -q[qa[3]] * deg, tA = q[qa[4]] * deg; /* knee flexion + */
    d->qfrc_passive[da[0]] += js_re_hip(tH, tK);
    d->qfrc_passive[da[3]] -= js_re_knee(tH, tK, tA); /* flexing moment acts on -knee_angle */
    d->qfrc_passive[da[4]] += js_re_ankle(tA, tK);
    d->qfrc_passive[da[1]] += js_anderson_moment(JS_A99_HIP_ADDUCTION, q[qa[1]]);
    d->qfrc_passive[da[2]] += js_anderson_moment(JS_A99_HIP_ROTATION, q[qa[2]]);
    d->qfrc_passive[da[5]] += js_anderson_moment(JS_A99_SUBTALAR, q[qa[5]]);
    d->qfrc_passive[da[6]] += js_anderson_moment(JS_A99_MTP, q[qa[6]]);
  }
}

static void js_contact_forces(const mjModel* m, mjData* d, js_body* b, const double* stretch) {
  double cop_num[2][2] = {{0, 0}, {0, 0}};
  memset(b->grf, 0, sizeof(b->grf));
  for (int c = 0; c < b->ncon; c++) {
    const double* p = d->site_xpos + 3 * b->con_site[c];
    double vel[6];
    mj_objectVelocity(m, d, mjOBJ_SITE, b->con_site[c], vel, 0);
    double f[3];
    f[2] = js_contact_normal(&b->contact, p[2], vel[5]);
    js_contact_friction(&b->contact, stretch + 2 * c, vel + 3, f[2], f);
    b->con_fz[c] = f[2];
    b->con_v[2 * c] = vel[3];
    b->con_v[2 * c + 1] = vel[4];
    int s = b->con_side[c];
    for (int k = 0; k < 3; k++) b->grf[s][k] += f[k];
    cop_num[s][0] += p[0] * f[2];
    cop_num[s][1] += p[1] * f[2];
    /* one wrench per body, about its COM: fewer Jacobians than one per point */
    double* w = b->con_wrench + 6 * c;
    const double* com = d->xipos + 3 * b->con_body[c];
    double r[3] = {p[0] - com[0], p[1] - com[1], p[2] - com[2]};
    w[0] = f[0]; w[1] = f[1]; w[2] = f[2];
    w[3] = r[1] * f[2] - r[2] * f[1];
    w[4] = r[2] * f[0] - r[0] * f[2];
    w[5] = r[0] * f[1] - r[1] * f[0];
  }
  for (int c = 0; c < b->ncon; c++) {
    if (b->con_first[c] < 0) continue; /* not the first point of its body */
    double w[6] = {0, 0, 0, 0, 0, 0};
    for (int k = c; k < b->ncon; k++) {
      if (b->con_body[k] != b->con_body[c]) continue;
      for (int j = 0; j < 6; j++) w[j] += b->con_wrench[6 * k + j];
    }
    if (w[0] != 0.0 || w[1] != 0.0 || w[2] != 0.0) {
      mj_applyFT(m, d, w, w + 3, d->xipos + 3 * b->con_body[c], b->con_body[c], d->qfrc_passive);
    }
  }
  for (int s = 0; s < 2; s++) {
    double fz = b->grf[s][2];
    b->grf[s][3] = fz > 1e-9 ? cop_num[s][0] / fz : 0.0; /* centre of pressure on the ground plane */
    b->grf[s][4] = fz > 1e-9 ? cop_num[s][1] / fz : 0.0;
    b->grf[s][5] = 0.0;
  }
}

static void js_passive(const mjModel* m, mjData* d, int instance) {
  js_body* b = (js_body*)d->plugin_data[instance];
  js_muscle_geometry(b, d);
  memset(b->qfrc_muscle, 0, m->nv * sizeof(double));
  for (int i = 0; i < b->nmus; i++) {
    double l_ce = d->act[b->act_adr[i] + 1];
    double f = js_tendon_force(&b->mus[i], b->l_mtu[i], l_ce);
    b->force[i] = f;
    const double* dl = b->dl_dq + i * JS_NLEG;
    const int* da = b->leg_dadr[b->side[i]];
    for (int j = 0; j < JS_NLEG; j++) {
      d->qfrc_passive[da[j]] -= dl[j] * f; /* moment arm = -dL/dq */
      b->qfrc_muscle[da[j]] -= dl[j] * f;
    }
  }
  js_passive_moments(b, d);
  js_contact_forces(m, d, b, d->plugin_state + m->plugin_stateadr[instance]);
}

static void js_act_dot(const mjModel* m, mjData* d, int instance) {
  js_body* b = (js_body*)d->plugin_data[instance];
  double dt = m->opt.timestep;
  for (int i = 0; i < b->nmus; i++) {
    int adr = b->act_adr[i];
    double u = d->ctrl[b->act_id[i]];
    u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
    double q = d->act[adr];
    double q_dot = js_activation_rate(u, q);
    /* clamp inside the plugin (act is not actlimited: that would clamp L_CE too) */
    if (q + dt * q_dot < JS_Q_MIN) q_dot = (JS_Q_MIN - q) / dt;
    if (q + dt * q_dot > 1.0) q_dot = (1.0 - q) / dt;
    double q_now = q < JS_Q_MIN ? JS_Q_MIN : (q > 1.0 ? 1.0 : q);
    double l_ce = d->act[adr + 1];
    double l_dot = js_fiber_rate(&b->mus[i], b->l_mtu[i], l_ce, q_now);
    double l_min = JS_LCE_MIN * b->mus[i].l_opt;
    if (l_ce + dt * l_dot < l_min) l_dot = (l_min - l_ce) / dt;
    d->act_dot[adr] = q_dot;
    d->act_dot[adr + 1] = l_dot;
  }
}

/* After integration: each contact point's friction spring stretches with the point and slips
 * where the spring force would exceed mu fz. */
static void js_advance(const mjModel* m, mjData* d, int instance) {
  js_body* b = (js_body*)d->plugin_data[instance];
  double* stretch = d->plugin_state + m->plugin_stateadr[instance];
  double dt = m->opt.timestep;
  for (int c = 0; c < b->ncon; c++) {
    double* s = stretch + 2 * c;
    const double* v = b->con_v + 2 * c;
    s[0] += v[0] * dt;
    s[1] += v[1] * dt;
    double f[2];
    if (js_contact_friction(&b->contact, s, v, b->con_fz[c], f)) {
      s[0] = -(f[0] + b->contact.kv * v[0]) / b->contact.kp;
      s[1] = -(f[1] + b->contact.kv * v[1]) / b->contact.kp;
    }
  }
}

static void js_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  js_body* b = (js_body*)d->plugin_data[instance];
  if (capability_bit & mjPLUGIN_PASSIVE) js_passive(m, d, instance);
  if (capability_bit & mjPLUGIN_ACTUATOR) {
    for (int i = 0; i < b->nmus; i++) d->actuator_force[b->act_id[i]] = b->force[i];
  }
  if ((capability_bit & mjPLUGIN_SENSOR) && b->sensor_adr >= 0) {
    double* out = d->sensordata + b->sensor_adr;
    memcpy(out, b->grf, sizeof(b->grf));
    memcpy(out + 12, b->force, b->nmus * sizeof(double));
    memcpy(out + 12 + b->nmus, b->qfrc_muscle, m->nv * sizeof(double));
  }
}

static int js_init(const mjModel* m, mjData* d, int instance) {
  js_body* b = js_create(m, instance);
  if (!b) return -1;
  d->plugin_data[instance] = (uintptr_t)b;
  return 0;
}

static void js_destroy(mjData* d, int instance) {
  js_free((js_body*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void js_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  memset(plugin_state, 0, m->plugin_statenum[instance] * sizeof(mjtNum));
}

static int js_nstate(const mjModel* m, int instance) { return 2 * js_count_contacts(m, instance); }

static int js_nsensordata(const mjModel* m, int instance, int sensor_id) {
  return 12 + js_nmuscles(m, instance) + m->nv;
}

mjPLUGIN_LIB_INIT(jumpsim) {
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = "jumpsim.body";
  p.capabilityflags = mjPLUGIN_ACTUATOR | mjPLUGIN_PASSIVE | mjPLUGIN_SENSOR;
  p.needstage = mjSTAGE_VEL;
  p.nattribute = JS_NATTR;
  p.attributes = JS_ATTRIBUTES;
  p.nstate = js_nstate;
  p.nsensordata = js_nsensordata;
  p.init = js_init;
  p.destroy = js_destroy;
  p.reset = js_reset;
  p.compute = js_compute;
  p.advance = js_advance;
  p.actuator_act_dot = js_act_dot;
  mjp_registerPlugin(&p);
}

/* ---- functions for Python (ctypes): the same equations, for tests and the equilibrium solver ---- */

double jumpsim_force_length(double x) { return js_force_length(x); }
double jumpsim_pee_force_rel(double x) { return js_pee_force_rel(x); }
double jumpsim_tendon_force_rel(double l_see, double l_slack) { return js_tendon_force_rel(l_see, l_slack); }
double jumpsim_fiber_velocity_rel(double f, double q, double x) { return js_fiber_velocity_rel(f, q, x); }
double jumpsim_activation_rate(double u, double q) { return js_activation_rate(u, q); }
double jumpsim_cos_pennation(double l_ce, double l_opt, double pen) { return js_cos_pennation(l_ce, l_opt * sin(pen)); }
double jumpsim_re_hip(double tH, double tK) { return js_re_hip(tH, tK); }
double jumpsim_re_knee(double tH, double tK, double tA) { return js_re_knee(tH, tK, tA); }
double jumpsim_re_ankle(double tA, double tK) { return js_re_ankle(tA, tK); }
double jumpsim_contact_normal(const double* params, double pz, double vz) {
  return js_contact_normal((const js_contact*)params, pz, vz);
}
double jumpsim_minimal_activation(void) { return JS_Q_MIN; }

double jumpsim_tendon_force(const double* p, double l_mtu, double l_ce) {
  js_muscle mp = js_make_muscle(p);
  return js_tendon_force(&mp, l_mtu, l_ce);
}

double jumpsim_fiber_rate(const double* p, double l_mtu, double l_ce, double q) {
  js_muscle mp = js_make_muscle(p);
  return js_fiber_rate(&mp, l_mtu, l_ce, q);
}

/* CE length at which the isometric CE (+ PEE) force at activation q balances the tendon
 * (muscle-tendon equilibrium, zero fibre velocity), by bisection down to adjacent doubles (about 55
 * halvings of the bracket; once the midpoint rounds onto an end, further halvings return that same
 * midpoint, so stopping there gives the 100-halving answer bit for bit). */
double jumpsim_equilibrium_fiber_length(const double* p, double l_mtu, double q) {
  js_muscle m = js_make_muscle(p);
  const js_muscle* mp = &m;
  double lo = JS_LCE_MIN * mp->l_opt, hi = 3.0 * mp->l_opt;
  for (int it = 0; it < 100; it++) {
    double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) return mid;
    double rate = js_fiber_rate(mp, l_mtu, mid, q);
    if (rate > 0.0) lo = mid; else hi = mid; /* tendon pulls harder than the CE holds: longer */
  }
  return 0.5 * (lo + hi);
}

/* The same for n muscles at once (params: n records of 4, as above), into out[n]. */
void jumpsim_equilibrium_fiber_lengths(const double* params, const double* l_mtu, const double* q, int n,
                                       double* out) {
  for (int i = 0; i < n; i++) out[i] = jumpsim_equilibrium_fiber_length(params + 4 * i, l_mtu[i], q[i]);
}

/* Copies the muscle geometry of the last forward pass: lengths (nmus) and moment arms
 * (nmus x nv, -dL/dq on each DOF). Returns nmus, or -1 if the model has no jumpsim.body. */
int jumpsim_muscle_geometry(const mjModel* m, const mjData* d, double* length, double* moment_arm) {
  for (int i = 0; i < m->nplugin; i++) {
    const mjpPlugin* p = mjp_getPluginAtSlot(m->plugin[i]);
    if (!p || strcmp(p->name, "jumpsim.body")) continue;
    const js_body* b = (const js_body*)d->plugin_data[i];
    for (int k = 0; k < b->nmus; k++) {
      length[k] = b->l_mtu[k];
      double* row = moment_arm + k * m->nv;
      memset(row, 0, m->nv * sizeof(double));
      for (int j = 0; j < JS_NLEG; j++) row[b->leg_dadr[b->side[k]][j]] = -b->dl_dq[k * JS_NLEG + j];
    }
    return b->nmus;
  }
  return -1;
}
