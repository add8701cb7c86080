/* frames.c - named frames fixed on bodies: their storage in the model, the queries of their
 * placement, and their world pose. Frames are few next to bodies and looked up by name
 * outside the hot paths: a plain array searched in order. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "toolkit.h"

void mbd__frames_free(struct mbd__frame_set *fs)
{
    if (!fs)
        return;
    for (int i = 0; i < fs->count; i++)
        mbd__free(fs->frame[i].name);
    mbd__free(fs->frame);
    mbd__free(fs);
}

int mbd_model_frame_count(const mbd_model *m)
{
    return m && m->frames ? m->frames->count : 0;
}

int mbd_model_find_frame(const mbd_model *m, const char *name)
{
    if (!m || !name || !m->frames)
        return -1;
    for (int i = 0; i < m->frames->count; i++)
        if (strcmp(m->frames->frame[i].name, name) == 0)
            return i;
    return -1;
}

int mbd__frame_add(mbd_model *m, int body, const double pos[3], const double R[9],
                   const char *name, int *id)
{
    static const char *fn = "mbd_model_add_frame";
    if (!m)
        return mbd__fail(MBD_ERR_NULL, "%s: model is NULL", fn);
    if (m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the model is finalised and can no longer change", fn);
    char defname[32];
    snprintf(defname, sizeof defname, "frame%d", mbd_model_frame_count(m));
    if (!name)
        name = defname;
    if (!name[0])
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: empty frame name", fn);
    if (body < MBD_WORLD || body >= m->nbody)
        return mbd__fail(MBD_ERR_ARGUMENT, "frame '%s': body %d does not exist (bodies 0..%d, "
                         "or MBD_WORLD)", name, body, m->nbody - 1);
    if ((pos && mbd__find_nonfinite(pos, 3) >= 0) || mbd__find_nonfinite(R, 9) >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "frame '%s': non-finite placement", name);
    int other = mbd_model_find_frame(m, name);
    if (other >= 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "frame '%s': frame %d has that name already", name,
                         other);
    if (!m->frames && !(m->frames = mbd__calloc(1, sizeof *m->frames)))
        return mbd__fail(MBD_ERR_NOMEM, "frame '%s': out of memory", name);
    struct mbd__frame_set *fs = m->frames;
    if (fs->count == fs->cap) {
        int cap = fs->cap ? 2 * fs->cap : 8;
        mbd__frame *grown = mbd__realloc(fs->frame, (size_t)cap * sizeof *grown);
        if (!grown)
            return mbd__fail(MBD_ERR_NOMEM, "frame '%s': out of memory", name);
        fs->frame = grown;
        fs->cap = cap;
    }
    mbd__frame *f = &fs->frame[fs->count];
    if (!(f->name = mbd__strdup(name)))
        return mbd__fail(MBD_ERR_NOMEM, "frame '%s': out of memory", name);
    f->body = body;
    memcpy(f->R, R, sizeof f->R);
    if (pos)
        memcpy(f->p, pos, sizeof f->p);
    else
        memset(f->p, 0, sizeof f->p);
    if (id)
        *id = fs->count;
    fs->count++;
    return MBD_OK;
}

int mbd_model_add_frame(mbd_model *m, int body, const double pos[3], const double tb[3],
                        const char *name, int *id)
{
    static const double zero[3] = { 0.0, 0.0, 0.0 };
    if (tb && mbd__find_nonfinite(tb, 3) >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "frame '%s': non-finite angles", name ? name : "");
    double R[9];
    mbd_rotation_from_tait_bryan(R, tb ? tb : zero);
    return mbd__frame_add(m, body, pos, R, name, id);
}

const mbd__frame *mbd__frame_get(const mbd_model *m, int frame, const char *fn)
{
    if (!m) {
        mbd__fail(MBD_ERR_NULL, "%s: model is NULL", fn);
        return NULL;
    }
    int n = m->frames ? m->frames->count : 0;
    if (frame < 0 || frame >= n) {
        mbd__fail(MBD_ERR_ARGUMENT, "%s: frame %d does not exist (the model has %d)", fn, frame, n);
        return NULL;
    }
    return &m->frames->frame[frame];
}

const char *mbd_frame_name(const mbd_model *m, int frame)
{
    const mbd__frame *f = mbd__frame_get(m, frame, "mbd_frame_name");
    return f ? f->name : NULL;
}

int mbd_frame_body(const mbd_model *m, int frame)
{
    const mbd__frame *f = mbd__frame_get(m, frame, "mbd_frame_body");
    return f ? f->body : -2;
}

int mbd_frame_placement(const mbd_model *m, int frame, double R[9], double p[3])
{
    const mbd__frame *f = mbd__frame_get(m, frame, "mbd_frame_placement");
    if (!f)
        return m ? MBD_ERR_ARGUMENT : MBD_ERR_NULL;
    if (R)
        memcpy(R, f->R, sizeof f->R);
    if (p)
        memcpy(p, f->p, sizeof f->p);
    return MBD_OK;
}
