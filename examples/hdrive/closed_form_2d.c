/*
 * closed_form_2d.c - the paper's 2D model (appendix C): M from eq 44, H from eq 45.
 *
 * q = [y_p z_p y_LM theta_p], the order in which eqs 44-45 are written (eq 35 lists
 * theta_p third: a slip in the paper, see docs/paper.md). g is the signed z component of
 * gravity (-9.81), as in eq 41: V = -g (m1 z_p + m2 (z_p + y_LM sin + z21 cos)).
 */
#include <math.h>

#include "hdrive.h"

void hdrive2d_M(const hdrive2d_params *p, const double q[4], double M[16])
{
    const double m1 = p->m1, m2 = p->m2, z21 = p->z21;
    const double y_LM = q[2], s = sin(q[3]), c = cos(q[3]);

    /* eq 44, upper triangle row by row */
    M[0] = m1 + m2;
    M[1] = 0.0;
    M[2] = m2 * c;
    M[3] = -m2 * (y_LM * s + z21 * c);
    M[5] = m1 + m2;
    M[6] = m2 * s;
    M[7] = m2 * (y_LM * c - z21 * s);
    M[10] = m2;
    M[11] = -z21 * m2;
    M[15] = p->J1 + p->J2 + m2 * (y_LM * y_LM + z21 * z21);
    /* symmetric entries the paper skips */
    M[4] = M[1];
    M[8] = M[2];
    M[9] = M[6];
    M[12] = M[3];
    M[13] = M[7];
    M[14] = M[11];
}

void hdrive2d_H(const hdrive2d_params *p, const double q[4], const double qd[4], double H[4])
{
    const double m1 = p->m1, m2 = p->m2, z21 = p->z21, g = p->g;
    const double y_LM = q[2], s = sin(q[3]), c = cos(q[3]);
    const double y_LMd = qd[2], thd = qd[3];

    /* eq 45 */
    H[0] = -m2 * thd * ((2.0 * y_LMd - z21 * thd) * s + thd * y_LM * c);
    H[1] = m2 * thd * (2.0 * y_LMd * c - thd * (y_LM * s + z21 * c)) - g * (m1 + m2);
    H[2] = -m2 * (thd * thd * y_LM + g * s);
    H[3] = m2 * (2.0 * y_LMd * thd * y_LM + g * (z21 * s - y_LM * c));
}
