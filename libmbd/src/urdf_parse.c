/* urdf_parse.c - reading a URDF file with expat into link and joint records (docs/urdf.md).
 * Only dynamics is kept; everything else is skipped whole. The records go to urdf_build.c. */
#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "urdf_internal.h"

/* ---- failures ---------------------------------------------------------------------------- */

int mbd__urdf_fail(urdf *u, int status, unsigned long line, const char *fmt, ...)
{
    if (u->status < 0)
        return u->status;
    char text[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    /* keep the end of a long path: the line number and message matter more */
    size_t n = strlen(u->source);
    const char *src = n > 80 ? u->source + n - 80 : u->source;
    if (line)
        mbd__fail(status, "%s%s:%lu: %s", n > 80 ? "..." : "", src, line, text);
    else
        mbd__fail(status, "%s%s: %s", n > 80 ? "..." : "", src, text);
    u->status = status;
    if (u->xml)
        XML_StopParser(u->xml, XML_FALSE);
    return status;
}

int mbd__urdf_nomem(urdf *u)
{
    return mbd__urdf_fail(u, MBD_ERR_NOMEM, 0, "out of memory");
}

/* ---- numbers ------------------------------------------------------------------------------ */

/* One decimal number at s (after optional blanks): [+-]digits[.digits][(e|E)[+-]digits].
 * Returns the end, or NULL if there is none or it does not fit a finite double. strtod
 * alone would also take "nan", "inf", hex and the locale's decimal comma. */
static const char *scan_number(const char *s, double *out)
{
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r')
        s++;
    const char *t = s;
    int digits = 0;
    if (*t == '+' || *t == '-')
        t++;
    while (*t >= '0' && *t <= '9')
        t++, digits++;
    if (*t == '.') {
        t++;
        while (*t >= '0' && *t <= '9')
            t++, digits++;
    }
    if (!digits)
        return NULL;
    if (*t == 'e' || *t == 'E') {
        const char *e = t + 1;
        if (*e == '+' || *e == '-')
            e++;
        if (!(*e >= '0' && *e <= '9'))
            return NULL;
        while (*e >= '0' && *e <= '9')
            e++;
        t = e;
    }
    char buf[128];
    size_t n = (size_t)(t - s);
    if (n >= sizeof buf)
        return NULL;
    memcpy(buf, s, n);
    buf[n] = '\0';
    /* strtod reads the locale's decimal point */
    const char *dp = localeconv()->decimal_point;
    if (dp && dp[0] && dp[0] != '.' && !dp[1]) {
        char *p = strchr(buf, '.');
        if (p)
            *p = dp[0];
    }
    char *end;
    double v = strtod(buf, &end);
    if (*end != '\0' || !isfinite(v))
        return NULL;
    *out = v;
    return t;
}

static int only_blanks(const char *s)
{
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r')
        s++;
    return *s == '\0';
}

/* exactly n numbers separated by blanks */
static int parse_numbers(const char *s, double *v, int n)
{
    for (int i = 0; i < n; i++) {
        const char *t = scan_number(s, &v[i]);
        if (!t || (i + 1 < n && !(*t == ' ' || *t == '\t' || *t == '\n' || *t == '\r')))
            return -1;
        s = t;
    }
    return only_blanks(s) ? 0 : -1;
}

static const char *attr(const XML_Char **atts, const char *name)
{
    for (int i = 0; atts[i]; i += 2)
        if (strcmp(atts[i], name) == 0)
            return atts[i + 1];
    return NULL;
}

/* attribute name of element elem (of what) as n numbers; absent: keeps v, or fails if required */
static int get_numbers(urdf *u, const XML_Char **atts, const char *name, double *v, int n,
                       int required, const char *elem, const char *what)
{
    const char *s = attr(atts, name);
    unsigned long line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
    if (!s) {
        if (required)
            return mbd__urdf_fail(u, MBD_ERR_PARSE, line, "<%s> of %s: attribute %s is missing", elem,
                         what, name);
        return MBD_OK;
    }
    if (parse_numbers(s, v, n) != 0)
        return mbd__urdf_fail(u, MBD_ERR_PARSE, line, "<%s> of %s: bad %s=\"%.60s\" (expected %d finite number%s)",
                     elem, what, name, s, n, n > 1 ? "s" : "");
    return MBD_OK;
}

/* ---- the expat callbacks ---------------------------------------------------------------- */

static char *dup_attr(urdf *u, const XML_Char **atts, const char *name, const char *elem)
{
    const char *s = attr(atts, name);
    unsigned long line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
    if (!s || !s[0]) {
        mbd__urdf_fail(u, MBD_ERR_PARSE, line, "<%s> without a %s", elem, name);
        return NULL;
    }
    char *d = mbd__strdup(s);
    if (!d)
        mbd__urdf_nomem(u);
    return d;
}

static void start_link(urdf *u, const XML_Char **atts)
{
    if (u->nlink == u->caplink) {
        int cap = u->caplink ? 2 * u->caplink : 16;
        ulink *l = mbd__realloc(u->link, (size_t)cap * sizeof *l);
        if (!l) {
            mbd__urdf_nomem(u);
            return;
        }
        u->link = l;
        u->caplink = cap;
    }
    ulink *l = &u->link[u->nlink];
    memset(l, 0, sizeof *l);
    l->line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
    l->parent_joint = -1;
    l->name = dup_attr(u, atts, "name", "link");
    if (!l->name)
        return;
    u->nlink++;
    u->in_link = 1;
}

static void start_joint(urdf *u, const XML_Char **atts)
{
    static const char *types[] = { "revolute", "continuous", "prismatic", "fixed", "floating",
                                   "planar" };
    if (u->njoint == u->capjoint) {
        int cap = u->capjoint ? 2 * u->capjoint : 16;
        ujoint *j = mbd__realloc(u->joint, (size_t)cap * sizeof *j);
        if (!j) {
            mbd__urdf_nomem(u);
            return;
        }
        u->joint = j;
        u->capjoint = cap;
    }
    ujoint *j = &u->joint[u->njoint];
    memset(j, 0, sizeof *j);
    j->line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
    j->axis[0] = 1.0;
    j->parent = j->child = -1;
    j->mimic = -1;
    j->mimic_multiplier = 1.0;
    j->name = dup_attr(u, atts, "name", "joint");
    if (!j->name)
        return;
    u->njoint++;   /* owned from here on, freed with the others */
    const char *type = attr(atts, "type");
    int t = -1;
    for (int i = 0; type && i < 6; i++)
        if (strcmp(type, types[i]) == 0)
            t = i;
    if (t < 0) {
        if (type)
            mbd__urdf_fail(u, MBD_ERR_PARSE, j->line, "joint '%s': unknown type \"%.40s\"", j->name, type);
        else
            mbd__urdf_fail(u, MBD_ERR_PARSE, j->line, "joint '%s': attribute type is missing", j->name);
        return;
    }
    j->type = (enum urdf_type)t;
    u->in_joint = 1;
}

/* a child element of <joint>; returns 0 if it is not one the loader reads */
static int joint_element(urdf *u, const XML_Char *name, const XML_Char **atts)
{
    static const char *kinds[] = { "origin", "parent", "child", "axis", "limit", "dynamics",
                                   "mimic" };
    int k = -1;
    for (int i = 0; i < 7; i++)
        if (strcmp(name, kinds[i]) == 0)
            k = i;
    if (k < 0)
        return 0;
    ujoint *j = &u->joint[u->njoint - 1];
    unsigned long line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
    char what[96];
    snprintf(what, sizeof what, "joint '%.60s'", j->name);
    if (j->seen & (1u << k)) {
        mbd__urdf_fail(u, MBD_ERR_PARSE, line, "%s: a second <%s>", what, name);
        return 1;
    }
    j->seen |= 1u << k;
    switch (k) {
    case 0:
        if (get_numbers(u, atts, "xyz", j->xyz, 3, 0, name, what) == MBD_OK)
            get_numbers(u, atts, "rpy", j->rpy, 3, 0, name, what);
        break;
    case 1:
    case 2: {
        char *s = dup_attr(u, atts, "link", name);
        if (k == 1) {
            j->parent_name = s;
            j->parent_line = line;
        } else {
            j->child_name = s;
            j->child_line = line;
        }
        break;
    }
    case 3:
        j->axis_line = line;
        get_numbers(u, atts, "xyz", j->axis, 3, 0, name, what);
        break;
    case 4:
        j->has_limit = 1;
        if (get_numbers(u, atts, "lower", &j->lower, 1, 0, name, what) == MBD_OK &&
            get_numbers(u, atts, "upper", &j->upper, 1, 0, name, what) == MBD_OK &&
            get_numbers(u, atts, "effort", &j->effort, 1, 0, name, what) == MBD_OK)
            get_numbers(u, atts, "velocity", &j->velocity, 1, 0, name, what);
        break;
    case 5:
        if (get_numbers(u, atts, "damping", &j->damping, 1, 0, name, what) == MBD_OK)
            get_numbers(u, atts, "friction", &j->friction, 1, 0, name, what);
        break;
    default:
        j->mimic_line = line;
        j->mimic_name = dup_attr(u, atts, "joint", name);
        if (j->mimic_name &&
            get_numbers(u, atts, "multiplier", &j->mimic_multiplier, 1, 0, name, what) == MBD_OK)
            get_numbers(u, atts, "offset", &j->mimic_offset, 1, 0, name, what);
        break;
    }
    return 1;
}

/* a child element of <inertial>; returns 0 if it is not one the loader reads */
static int inertial_element(urdf *u, const XML_Char *name, const XML_Char **atts)
{
    static const char *kinds[] = { "origin", "mass", "inertia" };
    static const char *moments[] = { "ixx", "ixy", "ixz", "iyy", "iyz", "izz" };
    int k = -1;
    for (int i = 0; i < 3; i++)
        if (strcmp(name, kinds[i]) == 0)
            k = i;
    if (k < 0)
        return 0;
    ulink *l = &u->link[u->nlink - 1];
    unsigned long line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
    char what[96];
    snprintf(what, sizeof what, "link '%.60s'", l->name);
    if (u->inertial_seen & (1u << k)) {
        mbd__urdf_fail(u, MBD_ERR_PARSE, line, "%s: a second <%s> in <inertial>", what, name);
        return 1;
    }
    u->inertial_seen |= 1u << k;
    if (k == 0) {
        if (get_numbers(u, atts, "xyz", u->in_xyz, 3, 0, name, what) == MBD_OK)
            get_numbers(u, atts, "rpy", u->in_rpy, 3, 0, name, what);
    } else if (k == 1) {
        if (get_numbers(u, atts, "value", &l->mass, 1, 1, name, what) == MBD_OK && l->mass < 0.0)
            mbd__urdf_fail(u, MBD_ERR_INERTIA, line, "<mass> of %s: negative mass %g", what, l->mass);
    } else {
        l->inertia_line = line;
        for (int i = 0; i < 6 && u->status == 0; i++)
            get_numbers(u, atts, moments[i], &u->in_raw[i], 1, 1, name, what);
    }
    return 1;
}

/* end of <inertial>: the tensor in link axes, I_link = R I R^T, and its checks */
static void end_inertial(urdf *u)
{
    ulink *l = &u->link[u->nlink - 1];
    unsigned long line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
    if (!(u->inertial_seen & 2u)) {
        mbd__urdf_fail(u, MBD_ERR_PARSE, line, "link '%s': <inertial> without <mass>", l->name);
        return;
    }
    if (!(u->inertial_seen & 4u)) {
        mbd__urdf_fail(u, MBD_ERR_PARSE, line, "link '%s': <inertial> without <inertia>", l->name);
        return;
    }
    const double *r = u->in_raw;
    double Iin[9] = { r[0], r[1], r[2], r[1], r[3], r[4], r[2], r[4], r[5] };
    double R[9], T[9];
    mbd_rotation_from_rpy(R, u->in_rpy);
    mbd__mat3_mul(T, R, Iin);
    mbd__mat3_mul_t(l->I, T, R);
    for (int i = 0; i < 3; i++)   /* exactly symmetric again after rounding */
        for (int k = i + 1; k < 3; k++)
            l->I[3 * k + i] = l->I[3 * i + k] = 0.5 * (l->I[3 * i + k] + l->I[3 * k + i]);
    memcpy(l->com, u->in_xyz, sizeof l->com);
    l->has_inertial = 1;
    /* the tensor's tests need the model's length scale: after parsing (urdf_build.c) */
}

/* A xacro file (macros, properties, ${...} expressions, $(find ...) substitutions) is not
 * URDF until xacro has expanded it: refused at its first xacro construct, anywhere in the
 * file (also in parts the loader skips), rather than as a robot without links. */
static int xacro_construct(urdf *u, const XML_Char *name, const XML_Char **atts)
{
    unsigned long line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
    if (strncmp(name, "xacro:", 6) == 0) {
        mbd__urdf_fail(u, MBD_ERR_PARSE, line, "<%.60s> is a xacro element: run xacro first "
                       "(xacro FILE.xacro > FILE.urdf)", name);
        return 1;
    }
    for (int i = 0; atts[i]; i += 2)
        if (strstr(atts[i + 1], "${") || strstr(atts[i + 1], "$(")) {
            mbd__urdf_fail(u, MBD_ERR_PARSE, line, "<%.40s %.40s=\"%.60s\"> is a xacro "
                           "expression: run xacro first (xacro FILE.xacro > FILE.urdf)", name,
                           atts[i], atts[i + 1]);
            return 1;
        }
    return 0;
}

static void XMLCALL on_start(void *ud, const XML_Char *name, const XML_Char **atts)
{
    urdf *u = ud;
    u->depth++;
    if (u->status < 0 || xacro_construct(u, name, atts) || u->skip)
        return;
    int known = 0;
    if (u->depth == 1) {
        if (strcmp(name, "robot") != 0) {
            mbd__urdf_fail(u, MBD_ERR_PARSE, (unsigned long)XML_GetCurrentLineNumber(u->xml),
                  "the document is <%.40s>, not <robot>", name);
            return;
        }
        u->robot_line = (unsigned long)XML_GetCurrentLineNumber(u->xml);
        known = 1;
    } else if (u->depth == 2) {
        if (strcmp(name, "link") == 0) {
            start_link(u, atts);
            known = 1;
        } else if (strcmp(name, "joint") == 0) {
            start_joint(u, atts);
            known = 1;
        }
    } else if (u->depth == 3 && u->in_link) {
        if (strcmp(name, "inertial") == 0) {
            ulink *l = &u->link[u->nlink - 1];
            if (l->has_inertial || u->in_inertial) {
                mbd__urdf_fail(u, MBD_ERR_PARSE, (unsigned long)XML_GetCurrentLineNumber(u->xml),
                      "link '%s': a second <inertial>", l->name);
                return;
            }
            u->in_inertial = 1;
            u->inertial_seen = 0;
            memset(u->in_xyz, 0, sizeof u->in_xyz);
            memset(u->in_rpy, 0, sizeof u->in_rpy);
            memset(u->in_raw, 0, sizeof u->in_raw);
            known = 1;
        }
    } else if (u->depth == 3 && u->in_joint) {
        known = joint_element(u, name, atts);
    } else if (u->depth == 4 && u->in_inertial) {
        known = inertial_element(u, name, atts);
    }
    /* anything else (visual, collision, gazebo, transmission, calibration...) is skipped whole */
    if (!known)
        u->skip = u->depth;
}

static void XMLCALL on_end(void *ud, const XML_Char *name)
{
    urdf *u = ud;
    (void)name;
    if (u->skip == u->depth)
        u->skip = 0;
    else if (!u->skip && u->status == 0) {
        if (u->depth == 3 && u->in_inertial) {
            end_inertial(u);
            u->in_inertial = 0;
        } else if (u->depth == 2) {
            if (u->in_joint) {
                ujoint *j = &u->joint[u->njoint - 1];
                if (!j->parent_name || !j->child_name)
                    mbd__urdf_fail(u, MBD_ERR_PARSE, j->line, "joint '%s': no <%s link=...>", j->name,
                          j->parent_name ? "child" : "parent");
            }
            u->in_link = u->in_joint = 0;
        }
    }
    u->depth--;
}

/* entities could make a small file huge; URDF needs none */
static void XMLCALL on_entity(void *ud, const XML_Char *name, int is_param, const XML_Char *value,
                              int value_length, const XML_Char *base, const XML_Char *system_id,
                              const XML_Char *public_id, const XML_Char *notation)
{
    urdf *u = ud;
    (void)is_param; (void)value; (void)value_length; (void)base; (void)system_id;
    (void)public_id; (void)notation;
    mbd__urdf_fail(u, MBD_ERR_PARSE, (unsigned long)XML_GetCurrentLineNumber(u->xml),
          "entity declarations are not supported (<!ENTITY %.40s>)", name);
}

static const XML_Memory_Handling_Suite urdf_memory = { mbd__alloc, mbd__realloc, mbd__free };

static int mbd__urdf_begin_parse(urdf *u)
{
    u->xml = XML_ParserCreate_MM(NULL, &urdf_memory, NULL);
    if (!u->xml)
        return mbd__urdf_nomem(u);
    XML_SetUserData(u->xml, u);
    XML_SetElementHandler(u->xml, on_start, on_end);
    XML_SetEntityDeclHandler(u->xml, on_entity);
    return MBD_OK;
}

/* after XML_Parse* failed: our own message, or expat's */
static int parse_error(urdf *u)
{
    if (u->status < 0)
        return u->status;
    enum XML_Error e = XML_GetErrorCode(u->xml);
    if (e == XML_ERROR_NO_MEMORY)
        return mbd__urdf_nomem(u);
    return mbd__urdf_fail(u, MBD_ERR_PARSE, (unsigned long)XML_GetCurrentLineNumber(u->xml),
                 "XML error at column %lu: %s", (unsigned long)XML_GetCurrentColumnNumber(u->xml) + 1,
                 XML_ErrorString(e));
}

void mbd__urdf_free_records(urdf *u)
{
    if (u->xml)
        XML_ParserFree(u->xml);
    u->xml = NULL;
    for (int i = 0; i < u->nlink; i++) {
        mbd__free(u->link[i].name);
        mbd__free(u->link[i].note);
    }
    for (int i = 0; i < u->njoint; i++) {
        mbd__free(u->joint[i].name);
        mbd__free(u->joint[i].parent_name);
        mbd__free(u->joint[i].child_name);
        mbd__free(u->joint[i].note);
        mbd__free(u->joint[i].mimic_name);
    }
    mbd__free(u->link);
    mbd__free(u->joint);
}

/* ---- entry points ---------------------------------------------------------------------- */

mbd_urdf_options mbd_urdf_default_options(void)
{
    mbd_urdf_options o;
    memset(&o, 0, sizeof o);
    o.merge_fixed = 1;
    return o;
}

/* after parsing: the tree, the bodies, the model */
static int start(urdf *u, const char *source, const mbd_urdf_options *options, mbd_model **out)
{
    memset(u, 0, sizeof *u);
    snprintf(u->saved_message, sizeof u->saved_message, "%s", mbd_last_message());
    u->source = source;
    u->opt = options ? *options : mbd_urdf_default_options();
    if (out)
        *out = NULL;
    double arm = u->opt.armature_default;
    if (!(arm >= 0.0) || !isfinite(arm))
        return mbd__urdf_fail(u, MBD_ERR_ARGUMENT, 0, "armature_default %g: must be finite and "
                              ">= 0", arm);
    return mbd__urdf_begin_parse(u);
}

int mbd_urdf_load_string(const char *xml, size_t length, const mbd_urdf_options *options,
                         mbd_model **out)
{
    if (!out)
        return mbd__fail(MBD_ERR_NULL, "mbd_urdf_load_string: out is NULL");
    *out = NULL;
    if (!xml)
        return mbd__fail(MBD_ERR_NULL, "mbd_urdf_load_string: xml is NULL");
    urdf u;
    if (start(&u, "<string>", options, out) < 0) {
        mbd__urdf_free_records(&u);
        return u.status;
    }
    /* expat takes int lengths: feed huge strings in pieces */
    const size_t piece = (size_t)1 << 30;
    int ok = 1;
    do {
        size_t n = length < piece ? length : piece;
        length -= n;
        ok = XML_Parse(u.xml, xml, (int)n, length == 0) != XML_STATUS_ERROR;
        xml += n;
    } while (ok && length > 0);
    if (!ok) {
        parse_error(&u);
        mbd__urdf_free_records(&u);
        return u.status;
    }
    return mbd__urdf_finish(&u, out);
}

int mbd_urdf_load_file(const char *path, const mbd_urdf_options *options, mbd_model **out)
{
    if (!out)
        return mbd__fail(MBD_ERR_NULL, "mbd_urdf_load_file: out is NULL");
    *out = NULL;
    if (!path)
        return mbd__fail(MBD_ERR_NULL, "mbd_urdf_load_file: path is NULL");
    FILE *f = fopen(path, "rb");
    if (!f)
        return mbd__fail(MBD_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    urdf u;
    if (start(&u, path, options, out) < 0) {
        fclose(f);
        mbd__urdf_free_records(&u);
        return u.status;
    }
    int ok = 1;
    for (;;) {
        enum { CHUNK = 1 << 16 };
        void *buf = XML_GetBuffer(u.xml, CHUNK);
        if (!buf) {
            ok = 0;
            break;
        }
        size_t n = fread(buf, 1, CHUNK, f);
        if (ferror(f)) {
            mbd__urdf_fail(&u, MBD_ERR_IO, 0, "read error: %s", strerror(errno));
            ok = 0;
            break;
        }
        int last = n < CHUNK;
        if (XML_ParseBuffer(u.xml, (int)n, last) == XML_STATUS_ERROR) {
            ok = 0;
            break;
        }
        if (last)
            break;
    }
    fclose(f);
    if (!ok) {
        parse_error(&u);
        mbd__urdf_free_records(&u);
        return u.status;
    }
    return mbd__urdf_finish(&u, out);
}

