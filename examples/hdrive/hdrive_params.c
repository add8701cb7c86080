/*
 * hdrive_params.c - the H-drive's parameters, each with its source.
 *
 * The paper gives the actuator data (Table I), the friction of the linear axis and the base
 * plate (300 x 300 x 10 mm aluminium) but not the masses, inertias and offsets (they came
 * from a parameter file that is not published). What can be derived is derived here from
 * dimensions and densities; everything else is marked "assumed" with the reason.
 * Frames: platform frame at the plate's geometric centre, e3 up, the beam slides along e2,
 * the two linear actuators' legs sit at x = +-lin_leg_offset.
 */
#include <string.h>

#include "hdrive.h"

/* A body being assembled from parts: mass, first moment and the second moment
 * sum m (|r|^2 I - r r^T) + J_c about the assembly frame's origin. */
typedef struct assembly {
    double mass;
    double moment[3];
    double inertia[9];
} assembly;

/* adds a part of mass m, centre of mass c and inertia Jc about c (part axes = assembly axes) */
static void add_part(assembly *a, double m, const double c[3], const double Jc[9])
{
    const double r2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    a->mass += m;
    for (int i = 0; i < 3; i++) {
        a->moment[i] += m * c[i];
        for (int j = 0; j < 3; j++)
            a->inertia[3 * i + j] += Jc[3 * i + j] + m * ((i == j ? r2 : 0.0) - c[i] * c[j]);
    }
}

/* total mass, centre of mass and inertia about the centre of mass (parallel-axis theorem) */
static void assembly_result(const assembly *a, double *mass, double com[3], double J[9])
{
    double c[3];
    for (int i = 0; i < 3; i++)
        c[i] = a->moment[i] / a->mass;
    const double r2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            J[3 * i + j] = a->inertia[3 * i + j] - a->mass * ((i == j ? r2 : 0.0) - c[i] * c[j]);
    *mass = a->mass;
    memcpy(com, c, sizeof c);
}

/* solid box of mass m and edges lx, ly, lz along the axes, about its centre */
static void box_inertia(double J[9], double m, double lx, double ly, double lz)
{
    memset(J, 0, 9 * sizeof *J);
    J[0] = m / 12.0 * (ly * ly + lz * lz);
    J[4] = m / 12.0 * (lx * lx + lz * lz);
    J[8] = m / 12.0 * (lx * lx + ly * ly);
}

/* solid cylinder of mass m, radius r, height h, axis e3, about its centre */
static void cylinder_inertia(double J[9], double m, double r, double h)
{
    memset(J, 0, 9 * sizeof *J);
    J[0] = J[4] = m / 12.0 * (3.0 * r * r + h * h);
    J[8] = 0.5 * m * r * r;
}

/* thin rod of mass m from the origin to the point e, about its centre: m L^2/12 (I - u u^T) */
static void rod_inertia(double J[9], double m, const double e[3])
{
    const double L2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            J[3 * i + j] = m / 12.0 * ((i == j ? L2 : 0.0) - e[i] * e[j]);
}

void hdrive_default_params(hdrive_params *p)
{
    static const double zero3[9];
    double J[9];
    memset(p, 0, sizeof *p);

    /* ---- body 1: platform = base plate + magnet tracks + bearings (paper, section III.A) */
    {
        assembly a = {0};
        /* base plate: 300 x 300 x 10 mm aluminium (paper, section IV), density 2700 kg/m^3
         * (aluminium handbook value): m = 0.3 * 0.3 * 0.01 * 2700 = 2.43 kg. Its centre is
         * the platform's geometric centre, the reference point of x_p, y_p, z_p. */
        const double plate_m = 0.300 * 0.300 * 0.010 * 2700.0;
        const double plate_c[3] = {0.0, 0.0, 0.0};
        box_inertia(J, plate_m, 0.300, 0.300, 0.010);
        add_part(&a, plate_m, plate_c, J);
        /* two magnet tracks of the ironless linear motors, along e2 at x = +-0.12 m on top of
         * the plate: assumed 0.45 kg each, 20 x 280 x 30 mm (typical U-channel magnet track
         * for a 10 N continuous motor); centre 5 + 15 mm above the plate's centre plane */
        const double track_m = 0.45;
        box_inertia(J, track_m, 0.020, 0.280, 0.030);
        for (int side = -1; side <= 1; side += 2) {
            const double c[3] = {side * 0.120, 0.0, 0.020};
            add_part(&a, track_m, c, J);
        }
        /* four roller-bearing rails and carriages of the beam's guides, lumped as point
         * masses of 0.06 kg at the tracks' ends: assumed (miniature rail guides) */
        for (int sx = -1; sx <= 1; sx += 2)
            for (int sy = -1; sy <= 1; sy += 2) {
                const double c[3] = {sx * 0.135, sy * 0.130, 0.012};
                add_part(&a, 0.06, c, zero3);
            }
        /* cable carrier clamp and connector block in one corner: assumed 0.12 kg point mass;
         * it is what moves the centre of mass off the centre in x and y (and makes J1
         * non-diagonal), as a real platform would be */
        {
            const double c[3] = {0.100, -0.080, 0.020};
            add_part(&a, 0.12, c, zero3);
        }
        assembly_result(&a, &p->m1, p->r1lcl, p->J1);
    }

    /* ---- body 2: beam with the linear motors' coils and the rotary motor's stator ---- */
    {
        assembly a = {0};
        /* aluminium beam bridging the legs: 280 x 40 x 20 mm, density 2700 kg/m^3 (assumed
         * section; dimensions chosen to span the tracks): m = 0.605 kg */
        const double beam_m = 0.280 * 0.040 * 0.020 * 2700.0;
        const double beam_c[3] = {0.0, 0.0, 0.0};
        box_inertia(J, beam_m, 0.280, 0.040, 0.020);
        add_part(&a, beam_m, beam_c, J);
        /* two coil units (forcers) at the legs, x = +-0.12 m, hanging 15 mm below the beam
         * into the tracks: assumed 0.12 kg each, 20 x 60 x 30 mm */
        box_inertia(J, 0.12, 0.020, 0.060, 0.030);
        for (int side = -1; side <= 1; side += 2) {
            const double c[3] = {side * 0.120, 0.0, -0.015};
            add_part(&a, 0.12, c, J);
        }
        /* rotary motor stator and housing under the beam centre, offset 8 mm in y to one side
         * of the beam: assumed 0.18 kg cylinder, radius 20 mm, height 25 mm */
        cylinder_inertia(J, 0.18, 0.020, 0.025);
        {
            const double c[3] = {0.0, 0.008, -0.020};
            add_part(&a, 0.18, c, J);
        }
        assembly_result(&a, &p->m2, p->r2lcl, p->J2);
    }
    /* beam frame origin (the beam's centre at y_LM = 0) from the plate's centre: assumed
     * 45 mm above it (track height plus the beam's half thickness); 3 mm in x and -5 mm in y
     * as mounting offsets of the guides (also exercises every term of the model) */
    p->r21[0] = 0.003;
    p->r21[1] = -0.005;
    p->r21[2] = 0.045;

    /* ---- body 3: rotor + arm -------------------------------------------------------- */
    {
        assembly a = {0};
        /* rotor: steel-and-magnet disc on the motor axis, assumed 0.08 kg, radius 15 mm,
         * height 15 mm, centred 5 mm below the joint */
        cylinder_inertia(J, 0.08, 0.015, 0.015);
        {
            const double c[3] = {0.0, 0.0, -0.005};
            add_part(&a, 0.08, c, J);
        }
        /* arm: thin aluminium rod of 0.15 kg from the axis to its tip e, bent slightly down
         * and sideways (assumed 120 mm reach); the tip also carries a 0.07 kg tool (assumed).
         * The bend makes J3 fully non-diagonal. */
        const double tip[3] = {0.120, 0.015, -0.020};
        rod_inertia(J, 0.15, tip);
        {
            const double c[3] = {0.5 * tip[0], 0.5 * tip[1], 0.5 * tip[2]};
            add_part(&a, 0.15, c, J);
        }
        add_part(&a, 0.07, tip, zero3);
        assembly_result(&a, &p->m3, p->r3lcl, p->J3);
        memcpy(p->tool, tip, sizeof p->tool);   /* the tool's point is the frame "tool" */
    }
    /* arm joint (rotary motor axis) from the beam frame origin: assumed 30 mm below the beam
     * centre, on the stator's axis 8 mm to the side in y, 2 mm in x (mounting tolerance) */
    p->r32[0] = 0.002;
    p->r32[1] = 0.008;
    p->r32[2] = -0.030;

    /* standard gravity; world gravity is (0, 0, -gravity) */
    p->gravity = 9.81;

    /* ---- actuators: Table I of the paper ---- */
    p->lin_motor_constant = 11.4;   /* N/A, per linear actuator (Table I) */
    p->lin_peak_current = 3.1;      /* A (Table I) */
    p->lin_cont_current = 0.87;     /* A (Table I) */
    p->lin_cont_force = 10.0;       /* N (Table I) */
    p->rot_motor_constant = 0.144;  /* N m/A (Table I) */
    p->rot_peak_current = 10.8;     /* A (Table I) */
    p->rot_cont_current = 1.92;     /* A (Table I) */
    p->rot_cont_torque = 0.28;      /* N m (Table I) */
    p->lin_actuator_count = 2;      /* two linear actuators in parallel (paper, section II) */
    p->lin_leg_offset = 0.120;      /* m, assumed: the legs sit on the magnet tracks above */

    /* ---- friction ---- */
    p->lin_friction = 2.0;          /* N, Coulomb on the linear axis (paper, section V) */
    p->rot_friction = 0.005;        /* N m, assumed: ~2% of the rotary motor's continuous
                                       torque, typical of a bearing-supported ironless rotor */
    p->friction_smoothing_velocity = 1e-3; /* m/s or rad/s, assumed: far below the profiles'
                                               speeds, so friction is at full value while moving */
    p->lin_friction_mu = 0.0;       /* the paper's friction is a constant 2 N; the demo's second
                                       run adds a load-dependent part (main.c, --guide-mu) */
    p->lin_guide_spacing = 0.270;   /* m: the rails under the carriages at x = +-0.135 above */

    /* ---- motor windings: not in Table I; assumed, typical of motors of these constants ---- */
    p->lin_resistance = 8.0;        /* ohm per linear actuator, assumed */
    p->rot_resistance = 1.5;        /* ohm, assumed */
}
