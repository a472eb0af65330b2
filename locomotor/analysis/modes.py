"""Names for the eigenvalues of a return map's Jacobian, read from their
eigenvectors: how much of each named motion (a model's own measure, e.g. a
hopper's forward speed, body pitch, leg swing and bounce) an eigenvector
carries decides which mode it is.  The measure is the model's; the
assignment here is not."""
from __future__ import annotations

import numpy as np

__all__ = ["label_eigenvalues"]


def label_eigenvalues(lam, shares, names, real_label: str, pair_labels, *, zero: float = 1e-5) -> list[dict]:
    """Label the eigenvalues ``lam`` by ``shares`` (one row per eigenvalue:
    its eigenvector's share of each motion in ``names``).

    "along-flow" for the section's zero eigenvalues (|lambda| < ``zero``);
    ``real_label`` (one of ``names``) for the real eigenvalue with the largest
    share of that motion; each of ``pair_labels`` (in order) for the free
    complex pair with the largest share of its motion; a conjugate takes its
    partner's label, and any other eigenvalue its largest motion's name,
    with "-like" added when a mode already goes by that name.  Returns a
    list of dicts (eigenvalue, modulus, argument, label, shares), largest
    |lambda| first."""
    names = tuple(names)
    order = np.argsort(-np.abs(lam))
    labels = {}
    for i in order:
        if abs(lam[i]) < zero:
            labels[i] = "along-flow"
    real = [i for i in order if i not in labels and abs(lam[i].imag) < 1e-9]
    upper = [i for i in order if i not in labels and lam[i].imag > 1e-9]
    if real:
        col = names.index(real_label)
        labels[max(real, key=lambda i: shares[i][col])] = real_label
    for name in pair_labels:
        col = names.index(name)
        free = [i for i in upper if i not in labels]
        if free:
            labels[max(free, key=lambda i: shares[i][col])] = name
    out = []
    for i in order:
        name = labels.get(i)
        if name is None:
            conj = [j for j in upper if abs(lam[j] - np.conj(lam[i])) < 1e-9 * max(1, abs(lam[i]))]
            name = labels.get(conj[0]) if conj else None
        if name is None:
            name = names[int(np.argmax(shares[i]))]
            # a second mode mostly of the same motion: say which kind it is
            name += "-like" if name in labels.values() else ""
        out.append({"eigenvalue": complex(lam[i]), "modulus": float(abs(lam[i])),
                    "argument": float(abs(np.angle(lam[i]))), "label": name,
                    "shares": dict(zip(names, map(float, shares[i])))})
    return out
