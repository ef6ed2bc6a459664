/* C test of the flexbody C interface (run by crates/capi/tests/c_program.rs, `make test-c`):
 * steps the bundled flexible pendulum and compares every recorded value bit for bit with the
 * CSV files `simulate` writes for the same scene; sets an input mid-run; saves, steps,
 * restores and steps again; checks the error paths (missing file, unknown key, NaN input,
 * NULL handle, a call after a failed step).
 *
 * usage: pendulum SCENE CSV_DIR FAILING_SCENE TYPO_SCENE MISSING_SCENE
 * Prints "MISSING: <message>" and "TYPO: <message>" for the caller to compare with the CLI's
 * messages; exits 0 when every check passed. */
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

/* Reads `<dir>/<name>.csv` (header line, then time and `columns` values per line) into a new
 * array of rows × (1 + columns) doubles. */
static double *read_csv(const char *dir, const char *name, size_t columns, size_t *rows) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s.csv", dir, name);
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    size_t cap = 1024, n = 0, width = columns + 1;
    double *data = malloc(cap * width * sizeof(double));
    char line[65536];
    if (!fgets(line, sizeof line, f)) exit(2); /* header */
    while (fgets(line, sizeof line, f)) {
        if (n == cap) {
            cap *= 2;
            data = realloc(data, cap * width * sizeof(double));
        }
        char *p = line;
        for (size_t c = 0; c < width; c++) {
            data[n * width + c] = strtod(p, &p); /* correctly rounded: the same bits */
            if (*p == ',') p++;
        }
        n++;
    }
    fclose(f);
    *rows = n;
    return data;
}

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* The recorded values of output `name` (rows × columns) in a new array. */
static double *values_of(FlexbodySimulation *sim, const char *name, size_t columns, size_t *rows) {
    MUST(flexbody_output_rows(sim, rows));
    double *v = malloc((*rows) * columns * sizeof(double) + 1);
    MUST(flexbody_output_values(sim, name, v, (*rows) * columns));
    return v;
}

/* The whole run equals `simulate`'s CSV files bit for bit. */
static void run_equals_simulate(const char *scene, const char *csv_dir) {
    FlexbodySimulation *sim = NULL;
    MUST(flexbody_open(scene, &sim));
    if (!sim) return;
    size_t outputs = 0;
    MUST(flexbody_output_count(sim, &outputs));
    CHECK(outputs == 2, "2 outputs, got %zu", outputs);
    double end = 0.0;
    MUST(flexbody_end_time(sim, &end));
    MUST(flexbody_run_until(sim, end));
    size_t rows = 0;
    MUST(flexbody_output_rows(sim, &rows));
    double *times = malloc(rows * sizeof(double));
    MUST(flexbody_output_times(sim, times, rows));
    for (size_t o = 0; o < outputs; o++) {
        const char *name = NULL;
        size_t columns = 0;
        MUST(flexbody_output_name(sim, o, &name));
        MUST(flexbody_output_columns(sim, o, &columns));
        size_t csv_rows = 0, got_rows = 0;
        double *csv = read_csv(csv_dir, name, columns, &csv_rows);
        double *got = values_of(sim, name, columns, &got_rows);
        CHECK(csv_rows == got_rows, "%s: %zu rows, simulate %zu", name, got_rows, csv_rows);
        size_t differ = 0;
        for (size_t r = 0; r < got_rows && r < csv_rows; r++) {
            if (!same_bits(times[r], csv[r * (columns + 1)])) differ++;
            for (size_t c = 0; c < columns; c++)
                if (!same_bits(got[r * columns + c], csv[r * (columns + 1) + 1 + c])) differ++;
        }
        CHECK(differ == 0, "%s: %zu values differ from simulate's", name, differ);
        printf("output %s: %zu rows x %zu columns equal simulate bit for bit\n", name, got_rows, columns);
        /* the last row alone, as a co-simulation loop reads it after each step */
        double *last = malloc(columns * sizeof(double));
        MUST(flexbody_output_latest(sim, name, last, columns));
        for (size_t c = 0; c < columns; c++)
            CHECK(same_bits(last[c], got[(got_rows - 1) * columns + c]), "%s: latest row, column %zu", name, c);
        free(last);
        free(csv);
        free(got);
    }
    /* a buffer too small is refused */
    double small[2];
    CHECK(flexbody_output_values(sim, "tip", small, 2) == FLEXBODY_STATUS_BUFFER_TOO_SMALL, "small buffer");
    CHECK(flexbody_output_latest(sim, "tip", small, 2) == FLEXBODY_STATUS_BUFFER_TOO_SMALL, "small buffer (latest)");
    CHECK(flexbody_output_latest(sim, "nope", small, 2) == FLEXBODY_STATUS_UNKNOWN_NAME, "unknown output (latest)");
    free(times);
    flexbody_close(sim);
}

/* An input set at t = 0.5: the rows before equal simulate's, the later ones differ; save →
 * run → restore → run repeats the same values. */
static void input_and_restore(const char *scene, const char *csv_dir) {
    FlexbodySimulation *sim = NULL;
    MUST(flexbody_open(scene, &sim));
    if (!sim) return;
    size_t inputs = 0;
    MUST(flexbody_input_count(sim, &inputs));
    CHECK(inputs == 6, "6 inputs, got %zu", inputs);
    const char *name = NULL, *unit = NULL;
    MUST(flexbody_input_name(sim, 1, &name));
    MUST(flexbody_input_unit(sim, 1, &unit));
    CHECK(name && strcmp(name, "push.fy") == 0, "input 1 is push.fy");
    CHECK(unit && strcmp(unit, "N") == 0, "push.fy in N");
    size_t variables = 0;
    MUST(flexbody_variable_count(sim, &variables));
    CHECK(variables == 6 + 3 + 3, "12 variables, got %zu", variables);
    int is_input = -1;
    MUST(flexbody_variable(sim, 6, &name, &unit, &is_input));
    CHECK(strcmp(name, "tip.x") == 0 && strcmp(unit, "m") == 0 && is_input == 0, "variable 6 is tip.x");

    MUST(flexbody_run_until(sim, 0.5));
    FlexbodySnapshot *saved = NULL;
    MUST(flexbody_save(sim, &saved));
    MUST(flexbody_set_input(sim, "push.fy", 50.0));
    double value = 0.0;
    MUST(flexbody_get_input(sim, "push.fy", &value));
    CHECK(value == 50.0, "push.fy reads back 50, got %g", value);
    MUST(flexbody_run_until(sim, 0.6));
    size_t rows_a = 0, rows_b = 0, csv_rows = 0;
    double *a = values_of(sim, "tip", 3, &rows_a);
    MUST(flexbody_restore(sim, saved));
    double t = -1.0;
    MUST(flexbody_time(sim, &t));
    CHECK(fabs(t - 0.5) < 1e-12, "restored to t = 0.5, got %.17g", t);
    MUST(flexbody_get_input(sim, "push.fy", &value));
    CHECK(value != 50.0, "the input went back with the restore");
    MUST(flexbody_set_input(sim, "push.fy", 50.0));
    MUST(flexbody_run_until(sim, 0.6));
    double *b = values_of(sim, "tip", 3, &rows_b);
    CHECK(rows_a == rows_b && rows_a == 601, "601 rows, got %zu and %zu", rows_a, rows_b);
    size_t differ = 0;
    for (size_t i = 0; i < rows_a * 3 && rows_a == rows_b; i++)
        if (!same_bits(a[i], b[i])) differ++;
    CHECK(differ == 0, "save/run/restore/run: %zu values differ", differ);
    double *csv = read_csv(csv_dir, "tip", 3, &csv_rows);
    size_t before = 0;
    for (size_t r = 0; r <= 500; r++)
        for (size_t c = 0; c < 3; c++)
            if (!same_bits(b[r * 3 + c], csv[r * 4 + 1 + c])) before++;
    CHECK(before == 0, "rows up to t = 0.5 equal simulate's (%zu differ)", before);
    CHECK(fabs(b[600 * 3 + 1] - csv[600 * 4 + 2]) > 1e-6, "the input moved the tip (%.3e)",
          fabs(b[600 * 3 + 1] - csv[600 * 4 + 2]));
    printf("input push.fy = 50 N at t = 0.5 s moved the tip by %.3e m at t = 0.6 s; restore repeated it bit for bit\n",
           fabs(b[600 * 3 + 1] - csv[600 * 4 + 2]));

    /* NaN input and unknown names are refused, the simulation goes on */
    CHECK(flexbody_set_input(sim, "push.fy", NAN) == FLEXBODY_STATUS_BAD_VALUE, "NaN input refused");
    CHECK(strstr(flexbody_last_error(), "not finite") != NULL, "NaN message: %s", flexbody_last_error());
    CHECK(flexbody_set_input(sim, "pull.fy", 1.0) == FLEXBODY_STATUS_UNKNOWN_NAME, "unknown input");
    CHECK(flexbody_run_until(sim, NAN) == FLEXBODY_STATUS_BAD_VALUE, "run_until NaN refused");
    CHECK(flexbody_output_values(sim, "toe", a, 3) == FLEXBODY_STATUS_UNKNOWN_NAME, "unknown output");
    MUST(flexbody_step(sim));
    flexbody_snapshot_free(saved);
    free(a);
    free(b);
    free(csv);
    flexbody_close(sim);
}

static void error_paths(const char *failing, const char *typo, const char *missing) {
    FlexbodySimulation *sim = (FlexbodySimulation *)1;
    CHECK(flexbody_open(missing, &sim) == FLEXBODY_STATUS_SCENE, "missing file");
    CHECK(sim == NULL, "no handle on an error");
    printf("MISSING: %s\n", flexbody_last_error());
    CHECK(flexbody_open(typo, &sim) == FLEXBODY_STATUS_SCENE, "unknown key");
    printf("TYPO: %s\n", flexbody_last_error());
    CHECK(flexbody_open(NULL, &sim) == FLEXBODY_STATUS_NULL_ARGUMENT, "NULL path");
    CHECK(flexbody_open(missing, NULL) == FLEXBODY_STATUS_NULL_ARGUMENT, "NULL out");
    CHECK(flexbody_step(NULL) == FLEXBODY_STATUS_NULL_ARGUMENT, "NULL handle");
    flexbody_close(NULL);
    flexbody_snapshot_free(NULL);

    /* a step that fails, and the calls after it */
    MUST(flexbody_open(failing, &sim));
    if (!sim) return;
    FlexbodySnapshot *start = NULL;
    MUST(flexbody_save(sim, &start));
    CHECK(flexbody_step(sim) == FLEXBODY_STATUS_RUNTIME, "the step fails");
    CHECK(strstr(flexbody_last_error(), "Newton did not converge") != NULL, "divergence message");
    int failed = 0;
    MUST(flexbody_failed(sim, &failed));
    CHECK(failed == 1, "stopped by the failure");
    CHECK(flexbody_step(sim) == FLEXBODY_STATUS_FAILED, "a step after the failure is refused");
    CHECK(flexbody_run_until(sim, 1.0) == FLEXBODY_STATUS_FAILED, "a run after the failure is refused");
    CHECK(strstr(flexbody_last_error(), "restore") != NULL, "says what to do: %s", flexbody_last_error());
    size_t rows = 0;
    MUST(flexbody_output_rows(sim, &rows));
    CHECK(rows == 1, "the rows before the failure stay readable (%zu)", rows);
    MUST(flexbody_restore(sim, start));
    MUST(flexbody_failed(sim, &failed));
    CHECK(failed == 0, "restore clears the failure");
    flexbody_snapshot_free(start);
    flexbody_close(sim);
}

int main(int argc, char **argv) {
    if (argc != 6) {
        fprintf(stderr, "usage: %s SCENE CSV_DIR FAILING_SCENE TYPO_SCENE MISSING_SCENE\n", argv[0]);
        return 2;
    }
    run_equals_simulate(argv[1], argv[2]);
    input_and_restore(argv[1], argv[2]);
    error_paths(argv[3], argv[4], argv[5]);
    if (failures) {
        fprintf(stderr, "%d checks failed\n", failures);
        return 1;
    }
    printf("all checks passed\n");
    return 0;
}
