/* pcvg_fp.h: the floating-point contract every build of the controller sources needs.
 *
 * Stated here because a tool that rebuilds the FMU from sources/ may pass none of our compiler options: each
 * operation rounds to double on its own, as in Python, so that C and Python agree to the bit.  No contraction
 * of a * b + c into a fused multiply-add (C99 7.12.2, the STDC FP_CONTRACT pragma) and no fast-math.
 * Compilers that implement the standard pragma get it below.  GCC does not implement it (it would warn that it
 * ignores it): GCC contracts only outside its ISO modes (so not under -std=c99; CMake's default is -std=gnu99)
 * and only on a target with an FMA instruction (FP_FAST_FMA from <math.h>), so that combination is refused
 * unless -ffp-contract=off is passed and stated by defining PCVG_FP_CONTRACT_OFF.  Libraries: the C library and
 * libm (-lm), nothing else.
 */
#ifndef PCVG_FP_H
#define PCVG_FP_H

#include <math.h>
#if defined(__FAST_MATH__)
#error "compiled with fast-math: the results would differ from the Python twin; compile without -ffast-math"
#endif
#if defined(__GNUC__) && !defined(__clang__)
#if !defined(__STRICT_ANSI__) && defined(FP_FAST_FMA) && !defined(PCVG_FP_CONTRACT_OFF)
#error "GCC in a GNU mode on an FMA target contracts a*b+c: compile with -std=c99, or with -ffp-contract=off -DPCVG_FP_CONTRACT_OFF"
#endif
#else
#pragma STDC FP_CONTRACT OFF
#endif

#endif
