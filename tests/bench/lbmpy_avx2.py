"""lbmpy's D3Q19 AA kernels for a machine without AVX-512.

The side-by-side harness in ../shared/peers/lbmpy-bench carries AVX-512
kernels only. On an AVX2 machine this script generates the same kernels (BGK,
in-place AA pattern, even and odd steps, float64 and float32, zero-centred
populations, the fzyx layout) with lbmpy for AVX2, and derives from the
harness a copy that runs them. Usage: lbmpy_avx2.py HARNESS_DIR OUT_DIR.
"""
import re
import sys
import warnings

import pystencils as ps
import sympy as sp
from lbmpy import LBMConfig, LBMOptimisation, LBStencil, Method, Stencil, create_lb_update_rule
from lbmpy.advanced_streaming.utility import Timestep

warnings.filterwarnings("ignore")
harness, out = sys.argv[1], sys.argv[2]
stencil = LBStencil(Stencil.D3Q19)


def kernel(name, dtype, timestep):
    src = ps.fields(f"src({stencil.Q}): {dtype}[3D]", layout="fzyx")
    method = LBMConfig(stencil=stencil, method=Method.SRT, relaxation_rate=sp.Symbol("omega"),
                       streaming_pattern="aa", timestep=timestep, zero_centered=True)
    update = create_lb_update_rule(lbm_config=method,
                                   lbm_optimisation=LBMOptimisation(symbolic_field=src,
                                                                    cse_global=True))
    config = ps.CreateKernelConfig(target=ps.Target.X86_AVX)
    config.default_dtype = dtype
    config.function_name = name
    config.cpu.openmp.enable = True
    config.cpu.vectorize.enable = True
    config.cpu.vectorize.assume_inner_stride_one = True
    return ps.get_code_str(ps.create_kernel(update, config))


codes = [kernel(f"aa_{step}_{p}_avx2", dtype, ts)
         for p, dtype in (("d", "float64"), ("f", "float32"))
         for step, ts in (("even", Timestep.EVEN), ("odd", Timestep.ODD))]
head = "#include <stdint.h>\n#include <math.h>\n#include <immintrin.h>\n#define RESTRICT __restrict__\n"
with open(f"{out}/lbmpy_avx2.c", "w") as f:
    f.write(head + "#define FUNC_PREFIX\n" + "\n".join(codes) + "\n")
order = ",".join("{%d,%d,%d}" % tuple(int(x) for x in d) for d in stencil)
with open(f"{out}/lbmpy_avx2.h", "w") as f:
    f.write(head + "".join(c.split("\n")[0].strip() + ";\n" for c in codes) +
            "static const int lb_c[19][3] = {%s};\n" % order)

# The harness, reduced to the plain-C reference and the AA kernels.
bench = open(f"{harness}/bench.c").read().replace('"lbmpy_kernels.h"', '"lbmpy_avx2.h"')
select = '''  if (!strcmp(kname,"cref")) is_cref = 1;
#ifdef USE_FLOAT
  else if (!strcmp(kname,"lbmpy_aa")) { kaa_even = aa_even_f_avx2; kaa_odd = aa_odd_f_avx2; inplace = 1; }
#else
  else if (!strcmp(kname,"lbmpy_aa")) { kaa_even = aa_even_d_avx2; kaa_odd = aa_odd_d_avx2; inplace = 1; }
#endif
'''
steps = [
    (r'#ifdef USE_FLOAT\n  if \(!strcmp\(kname,"cref"\)\).*?#endif\n', select),
    (r'  if \(!strcmp\(kname, "verify"\)\) \{.*?\n  \}\n\n', ""),
    (r'  else if \(!strcmp\(kname,"verify"\)\) ;\n', ""),
    (r'  else if \(kpull\) kpull\(.*?\);\n  else if \(kpull_nv\) kpull_nv\(.*?\);\n', ""),
]
for pattern, repl in steps:
    bench, count = re.subn(pattern, lambda m: repl, bench, flags=re.S)
    if count != 1:
        sys.exit(f"lbmpy_avx2.py: {harness}/bench.c changed; cannot adapt it ({pattern[:40]}...)")
with open(f"{out}/bench_avx2.c", "w") as f:
    f.write(bench)
