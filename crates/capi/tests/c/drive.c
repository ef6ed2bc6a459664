/* C test of a drive set-point as an input (run by crates/capi/tests/c_program.rs;
 * docs/theory.md §14.9, docs/embedding-c.md): steps the bundled rigid driven arm
 * (data/scenes/driven_arm.toml) and sets its input `hinge.velocity` between steps; every
 * recorded value must equal, bit for bit, the run of the same scene whose drive is the
 * equivalent `steps` table. Then the error paths of a drive input: NaN and ∞ are refused
 * (BAD_VALUE) and leave the set-point as it was, an unknown or misspelt name is refused
 * (UNKNOWN_NAME) with the names and the closest spelling, and the handle steps on afterwards.
 *
 * usage: drive ARM_SCENE STEPS_SCENE
 * Prints "NAN: <message>", "UNKNOWN: <message>" and "MISSPELT: <message>" for the caller to
 * compare with the Rust facade's messages; exits 0 when every check passed. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "flexbody.h"

static int failures = 0;

#define CHECK(cond, ...)                                              \
    do {                                                              \
        if (!(cond)) {                                                \
            fprintf(stderr, "FAILED %s:%d: ", __FILE__, __LINE__);    \
            fprintf(stderr, __VA_ARGS__);                             \
            fprintf(stderr, " (last error: %s)\n", flexbody_last_error()); \
            failures++;                                               \
        }                                                             \
    } while (0)

#define MUST(call) CHECK((call) == FLEXBODY_STATUS_OK, "%s", #call)

/* The set-point changes of the test: at the first step with t ≥ time, hinge.velocity = value
 * [rad/s] (the last two one step apart). The caller writes the same rows as a `steps` table. */
static const double CHANGES[][2] = {{0.05, 3.0}, {0.12, -1.0}, {0.121, 0.5}};
#define N_CHANGES (sizeof CHANGES / sizeof CHANGES[0])

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* Steps `sim` to its end time; with `cosim`, sets the changes of CHANGES before their steps. */
static void run_to_end(FlexbodySimulation *sim, int cosim) {
    double end = 0.0, h = 0.0, t = 0.0;
    MUST(flexbody_end_time(sim, &end));
    MUST(flexbody_step_size(sim, &h));
    MUST(flexbody_time(sim, &t));
    while (t < end - 1e-9) {
        for (size_t k = 0; cosim && k < N_CHANGES; k++)
            if (fabs(t - CHANGES[k][0]) < 0.5 * h) MUST(flexbody_set_input(sim, "hinge.velocity", CHANGES[k][1]));
        if (flexbody_step(sim) != FLEXBODY_STATUS_OK) {
            CHECK(0, "step at t = %g", t);
            return;
        }
        MUST(flexbody_time(sim, &t));
    }
}

/* The number of recorded values of all outputs of `a` that differ from `b`'s (or SIZE_MAX if
 * the shapes differ). */
static size_t differing_values(FlexbodySimulation *a, FlexbodySimulation *b) {
    size_t outputs_a = 0, outputs_b = 0, rows_a = 0, rows_b = 0, differ = 0;
    MUST(flexbody_output_count(a, &outputs_a));
    MUST(flexbody_output_count(b, &outputs_b));
    MUST(flexbody_output_rows(a, &rows_a));
    MUST(flexbody_output_rows(b, &rows_b));
    if (outputs_a != outputs_b || rows_a != rows_b) return SIZE_MAX;
    for (size_t o = 0; o < outputs_a; o++) {
        const char *name = NULL;
        size_t columns = 0;
        MUST(flexbody_output_name(a, o, &name));
        MUST(flexbody_output_columns(a, o, &columns));
        size_t n = rows_a * columns;
        double *x = malloc(n * sizeof(double) + 1), *y = malloc(n * sizeof(double) + 1);
        MUST(flexbody_output_values(a, name, x, n));
        MUST(flexbody_output_values(b, name, y, n));
        for (size_t i = 0; i < n; i++)
            if (!same_bits(x[i], y[i])) differ++;
        free(x);
        free(y);
    }
    return differ;
}

/* The drive is an input with its unit; set mid-run it equals the `steps` table bit for bit. */
static FlexbodySimulation *set_point_equals_steps_table(const char *arm, const char *steps) {
    FlexbodySimulation *cosim = NULL, *table = NULL;
    MUST(flexbody_open(arm, &cosim));
    MUST(flexbody_open(steps, &table));
    if (!cosim || !table) return NULL;
    size_t inputs = 0;
    MUST(flexbody_input_count(cosim, &inputs));
    CHECK(inputs == 7, "7 inputs (push.fx … push.tz, hinge.velocity), got %zu", inputs);
    const char *name = NULL, *unit = NULL;
    MUST(flexbody_input_name(cosim, 6, &name));
    MUST(flexbody_input_unit(cosim, 6, &unit));
    CHECK(name && strcmp(name, "hinge.velocity") == 0, "input 6 is hinge.velocity, got %s", name);
    CHECK(unit && strcmp(unit, "rad/s") == 0, "hinge.velocity in rad/s, got %s", unit);
    double own = 0.0;
    MUST(flexbody_get_input(cosim, "hinge.velocity", &own));
    CHECK(own == 2.0, "the scene's own set-point 2 rad/s, got %g", own);

    run_to_end(cosim, 1);
    run_to_end(table, 0);
    size_t differ = differing_values(cosim, table);
    CHECK(differ == 0, "set-points against the steps table: %zu values differ", differ);
    /* the drive followed the set-points: the rate column of the motor output at the end */
    double motor[6] = {0}; /* coordinate, prescribed, rate, reaction, power, prescribed_rate */
    MUST(flexbody_output_latest(cosim, "motor", motor, 6));
    CHECK(fabs(motor[2] - 0.5) < 1e-4, "the motor turns at the last set-point 0.5 rad/s, got %g", motor[2]);
    size_t rows = 0;
    MUST(flexbody_output_rows(cosim, &rows));
    printf("hinge.velocity set at t = 0.05, 0.12, 0.121 s: %zu rows of every output equal the steps table bit for bit; final rate %.6f rad/s\n",
           rows, motor[2]);
    flexbody_close(table);
    return cosim;
}

/* Bad values and names are refused, the set-point stays, the handle steps on. */
static void bad_drive_inputs(FlexbodySimulation *sim) {
    double before = 0.0, after = 0.0, t0 = 0.0, t1 = 0.0;
    MUST(flexbody_get_input(sim, "hinge.velocity", &before));
    CHECK(flexbody_set_input(sim, "hinge.velocity", NAN) == FLEXBODY_STATUS_BAD_VALUE, "NaN set-point refused");
    printf("NAN: %s\n", flexbody_last_error());
    CHECK(strstr(flexbody_last_error(), "not finite; give a finite value in rad/s") != NULL, "NaN message");
    CHECK(flexbody_set_input(sim, "hinge.velocity", INFINITY) == FLEXBODY_STATUS_BAD_VALUE, "infinite set-point refused");
    MUST(flexbody_get_input(sim, "hinge.velocity", &after));
    CHECK(same_bits(before, after), "the set-point stays %g after the refusals, got %g", before, after);

    /* a level the drive does not have, and a misspelt name */
    CHECK(flexbody_set_input(sim, "hinge.position", 1.0) == FLEXBODY_STATUS_UNKNOWN_NAME, "hinge.position refused");
    printf("UNKNOWN: %s\n", flexbody_last_error());
    CHECK(strstr(flexbody_last_error(), "hinge.velocity") != NULL, "the message lists the inputs");
    CHECK(flexbody_get_input(sim, "hinge.velocty", &after) == FLEXBODY_STATUS_UNKNOWN_NAME, "misspelt name refused");
    printf("MISSPELT: %s\n", flexbody_last_error());
    CHECK(strstr(flexbody_last_error(), "did you mean \"hinge.velocity\"?") != NULL, "the closest spelling");

    /* the handle is still usable: one more step at the kept set-point */
    int failed = -1;
    MUST(flexbody_failed(sim, &failed));
    CHECK(failed == 0, "a refused input does not stop the simulation");
    MUST(flexbody_time(sim, &t0));
    MUST(flexbody_step(sim));
    MUST(flexbody_time(sim, &t1));
    CHECK(t1 > t0, "stepped on from t = %g to %g", t0, t1);
    double motor[6] = {0}; /* coordinate, prescribed, rate, reaction, power, prescribed_rate */
    MUST(flexbody_output_latest(sim, "motor", motor, 6));
    CHECK(fabs(motor[2] - before) < 1e-4, "still turning at %g rad/s, got %g", before, motor[2]);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s ARM_SCENE STEPS_SCENE\n", argv[0]);
        return 2;
    }
    FlexbodySimulation *sim = set_point_equals_steps_table(argv[1], argv[2]);
    if (sim) {
        bad_drive_inputs(sim);
        flexbody_close(sim);
    }
    if (failures) {
        fprintf(stderr, "%d checks failed\n", failures);
        return 1;
    }
    printf("all checks passed\n");
    return 0;
}
