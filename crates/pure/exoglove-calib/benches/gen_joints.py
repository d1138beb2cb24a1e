# Writes a 1000-joint calibration file to stdout, for timing the release CLI (README, Calibration: Speed).
#   python3 crates/pure/exoglove-calib/benches/gen_joints.py pip 1 > /tmp/exact.toml     # random PIP geometries, exact alphas
#   python3 crates/pure/exoglove-calib/benches/gen_joints.py mixed 2 > /tmp/mixed.toml   # PIP and MP, +-0.3 deg alpha noise
#   time target/release/exoglove calibrate /tmp/mixed.toml --json > /dev/null
import math, random, sys
random.seed(int(sys.argv[2]))
kind = sys.argv[1]
out = []
n = 0
def alpha(l1, h, t):
    r1, r2 = math.hypot(h[0], h[1]), math.hypot(h[2], h[3])
    phi = math.atan2(h[0], h[1]) + math.atan2(h[2], h[3])
    ac = math.sqrt(r1*r1 + r2*r2 + 2*r1*r2*math.cos(math.radians(t) - phi))
    if ac > 2 * l1: return None
    return math.degrees(2 * math.asin(ac / (2 * l1)))
while n < 1000:
    if kind == "pip" or (kind == "mixed" and n % 2 == 0):
        l1, lo, hi, rel = 30.0, [20, 5, 20, 7], [30, 12, 30, 15], '["h1 < h3", "h2 < h4"]'
        h = [random.uniform(21, 29), random.uniform(6, 11), random.uniform(21, 29), random.uniform(8, 14)]
        if not (h[0] < h[2] and h[1] < h[3]): continue
    else:
        l1, lo, hi, rel = 35.0, [24.99, 20, 25, 10], [26, 25, 30, 16], '["h1 < h3", "h4 < h2"]'
        h = [random.uniform(25, 26), random.uniform(20.5, 24.5), random.uniform(25.5, 29.5), random.uniform(10.5, 15.5)]
        if not (h[0] < h[2] and h[3] < h[1]): continue
    noise = 0.0 if kind == "pip" else 0.3
    al = [alpha(l1, h, t) for t in (0, 30, 60, 90)]
    if any(a is None for a in al): continue
    al = [a + random.uniform(-noise, noise) for a in al]
    b = ", ".join(f"h{k+1} = [{lo[k]}, {hi[k]}]" for k in range(4))
    ps = ", ".join(f"{{ theta_deg = {t}.0, alpha_deg = [{a:.6f}] }}" for t, a in zip((0, 30, 60, 90), al))
    out.append(f'[[joint]]\nname = "j{n}.pip"\nl1_mm = {l1}\nrelations = {rel}\nbounds_mm = {{ {b} }}\nposture = [ {ps} ]\n')
    n += 1
print("\n".join(out))
