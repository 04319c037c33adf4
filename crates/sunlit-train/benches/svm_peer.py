"""liblinear (the peer of sunlit-train's solver) on HOG-sized data: writes the data for the Rust bench and prints
liblinear's median training time and objective. Usage: svm_peer.py PREFIX [REPEATS]."""
import sys
import time

import numpy as np
from liblinear import liblinearutil as ll

prefix = sys.argv[1]
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 5
rng = np.random.default_rng(1)
n, dim = 4000, 3780
y = (np.arange(n) % 3 == 0).astype(np.uint8)
x = (rng.random((n, dim)) * 0.2).astype(np.float32)
x[y == 1, ::7] += 0.05
x.tofile(prefix + ".x.f32")
y.tofile(prefix + ".y.u8")

# liblinear wants its own sparse format; conversion is not timed.
prob = ll.problem(np.where(y == 1, 1, -1).tolist(), x.astype(np.float64))
for name, s in (("squared_hinge", 1), ("hinge", 3)):
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        m = ll.train(prob, ll.parameter(f"-s {s} -c 0.01 -e 0.1 -B 1 -q"))
        times.append(time.perf_counter() - t)
    acc = ll.predict(np.where(y == 1, 1, -1).tolist(), x.astype(np.float64), m, "-q")[1][0]
    print(f"liblinear {name}: median {np.median(times) * 1e3:.1f} ms over {reps} (train accuracy {acc:.1f}%)")
