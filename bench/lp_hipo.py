"""HiGHS's interior points on the feasibility LP of a stable packing: IPX (the default), HiPO
(highspy[extras], solver="hipo") and the first-order PDLP, each twice in one run, on a settled
pack(N, "S", theta=0.4, seed=1) (settle with rotation free), both rotations.

    python bench/lp_hipo.py [N]      # default 2000
"""
import time, numpy as np, granpack as gp, sys
from granpack import stability as S
from granpack.settle import settle
n=int(sys.argv[1]) if len(sys.argv) > 1 else 2000
p=gp.pack(n,"S",theta=0.4,seed=1)
t=time.perf_counter(); q,rec=settle(p,rotation="free"); print("settle free %.1f s"%(time.perf_counter()-t), rec.converged, flush=True)
orig=S._highs_solve
for solver in ("ipm","hipo","pdlp","ipm","hipo"):
    def patched(A,b,lo,up,cost,tl,method,*a,**k):
        if method=="ipm": method=solver
        return orig(A,b,lo,up,cost,tl,method,*a,**k)
    S._highs_solve=patched
    for rot in ("free","locked"):
        t=time.perf_counter()
        try:
            r=S.check(q,rotation=rot); print(solver,rot,r.stable,"%.2f s"%(time.perf_counter()-t),{k:round(v,2) for k,v in r.timings.items()}, "cert eq %.1e"%r.certificate.equilibrium if r.certificate else "", flush=True)
        except Exception as e: print(solver,rot,"ERR",str(e)[:150],"%.2f s"%(time.perf_counter()-t), flush=True)
