"""Compare two touchdown CSVs column by column (by name; the text of every value: the CSV writer prints the shortest round-trip form, so equal text is equal bits). Usage: python3 tools/compare_csv.py A.csv B.csv (exit 1 on any difference)."""
import csv, sys
def load(p):
    with open(p) as f:
        r = csv.reader(f)
        head = next(r)
        cols = {h: [] for h in head}
        for row in r:
            for h, v in zip(head, row):
                cols[h].append(v)
    return head, cols
ha, a = load(sys.argv[1]); hb, b = load(sys.argv[2])
only_a = [h for h in ha if h not in b]; only_b = [h for h in hb if h not in a]
diff = [h for h in ha if h in b and a[h] != b[h]]
same = [h for h in ha if h in b and a[h] == b[h]]
print(f"{sys.argv[1]} vs {sys.argv[2]}: {len(same)} columns identical (text of every value), {len(diff)} differ {diff[:5]}, rows {len(a[ha[0]])}/{len(b[hb[0]])}, only in first {only_a}, only in second {only_b}")
sys.exit(1 if diff or only_a or only_b else 0)
