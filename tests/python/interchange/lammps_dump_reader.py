"""A reader of LAMMPS text dumps written from the format's description (LAMMPS manual, "dump" command:
each snapshot is a sequence of "ITEM: <name>" headers followed by their lines), independent of compacta's
writer: TIMESTEP (one integer), NUMBER OF ATOMS (one integer), BOX BOUNDS [xy xz yz] <flags> (three lines of
lo hi [tilt]), ATOMS <column names> (one line per atom); any other ITEM is read as lines to the next ITEM."""
import numpy as np


def read_dump(path):
    """A list of snapshots: {"timestep", "n", "box" (3 x 2 or 3 x 3), "boundary" (flags), "columns" (name ->
    array; integer columns as int64)}."""
    with open(path, encoding="ascii") as f:
        lines = f.read().splitlines()
    snapshots, k, current = [], 0, None
    while k < len(lines):
        line = lines[k]
        if not line.startswith("ITEM: "):
            raise ValueError(f"{path}:{k + 1}: expected an ITEM: header, got {line!r}")
        item = line[len("ITEM: "):]
        k += 1
        if item == "TIMESTEP":
            current = {"timestep": int(lines[k])}
            snapshots.append(current)
            k += 1
        elif item == "NUMBER OF ATOMS":
            current["n"] = int(lines[k])
            k += 1
        elif item.startswith("BOX BOUNDS"):
            words = item.split()[2:]
            tilted = words[:3] == ["xy", "xz", "yz"]
            current["boundary"] = words[3:] if tilted else words
            current["box"] = np.array([[float(v) for v in lines[k + a].split()] for a in range(3)])
            k += 3
        elif item.startswith("ATOMS"):
            names = item.split()[1:]
            rows = [lines[k + a].split() for a in range(current["n"])]
            if any(len(r) != len(names) for r in rows):
                raise ValueError(f"{path}: an atom line does not have {len(names)} columns")
            columns = {}
            for c, name in enumerate(names):
                text = [r[c] for r in rows]
                try:
                    columns[name] = np.array([int(t) for t in text], np.int64)
                except ValueError:
                    columns[name] = np.array([float(t) for t in text])
            current["columns"] = columns
            k += current["n"]
        else:
            while k < len(lines) and not lines[k].startswith("ITEM: "):
                k += 1
    return snapshots
