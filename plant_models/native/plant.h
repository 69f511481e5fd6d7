/* plant.h: the contract between the FMI framework (plant_core.c, plant_fmi2.c, plant_fmi3.c) and a plant
 * model (two_link.c, elfin3.c), after the Modelica Reference-FMUs.
 *
 * A build compiles the framework with exactly one model.  The generated header plant_config.h
 * (plant_models/native/generate.py, from the Python plant's own tables) gives the model's identity, its
 * variables in the value-reference order of the Python plant FMU, the parameter defaults and limits and the
 * model's constants, and includes the model's header, which defines `plant_model`: everything the arm is
 * (its constants derived from the parameters, and its state), as plain data with no pointers, so that a
 * copy of the struct is a copy of the arm.
 *
 * The model implements the four functions below; they mirror, operation for operation, the Python
 * classes named in the model's sources, so that the native plant agrees with the Python plant to the bit.
 */
#ifndef PLANT_H
#define PLANT_H

#include "plant_fp.h"   /* the floating-point contract every build needs */

#include <stddef.h>

/* Classes of the variables' elements: where a value lives in the instance (p, u or y; the independent
 * variable, FMI 3's time, is the instance's time). */
enum { PLANT_PARAMETER = 0, PLANT_INPUT = 1, PLANT_OUTPUT = 2, PLANT_INDEPENDENT = 3 };

/* One FMI variable: `count` elements (1 for a scalar, more for an FMI 3 array), each at
 * PLANT_ELEMENTS[first + k] = index into the class's array (p, u or y). */
typedef struct {
    const char *name;
    int cls;
    int first;
    int count;
} plant_variable;

/* A parameter's range, as plant_models.fmi.limits.check_parameters applies it: finite values must satisfy
 * lo < v (lo_open) or lo <= v, and v <= hi (and be whole numbers where `integer`); an infinite value is accepted only where the Python accepts it. */
typedef struct {
    int has_limit;
    double lo, hi;
    int lo_open;
    int pos_inf_ok, neg_inf_ok;
    int integer;            /* a whole number */
    const char *rule;
} plant_limit;

#define PLANT_MESSAGE_SIZE 600

#include "plant_config.h"   /* generated: counts, enums P_*, U_*, Y_*, tables, constants; the model header */

/* Check the model's own parameter rules (those of its Python parameter class) and build the arm at time
 * t0 from the parameters p.  Returns 0, or 1 with the reason in msg (naming the parameter and the rule). */
int plant_model_init(plant_model *m, const double *p, double t0, char *msg, size_t size);

/* The outputs the model publishes after initialisation and after each step (not the direct-feedthrough
 * ones): writes those entries of y. */
void plant_model_publish(const plant_model *m, double *y);

/* Advance the arm by dt holding the inputs u.  Returns 0, or 1 with the reason in msg (the state became
 * non-finite); the caller then restores the arm from its own copy, as PlantSlave.do_step does. */
int plant_model_step(plant_model *m, const double *u, double dt, char *msg, size_t size);

/* The direct-feedthrough outputs (PLANT_OUTPUT_FEEDTHROUGH) at the current state with the current inputs:
 * writes those entries of y.  `initialised` is 0 before a successful initialisation. */
void plant_model_feedthrough(const plant_model *m, int initialised, const double *u, double *y);

/* Python's repr() of a float ("0.1", "1e-05", "inf", "nan"), for messages. */
const char *plant_repr(double v, char *buf, size_t size);

#endif
