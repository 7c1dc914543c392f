# Generated models of the scaling measurements (docs/performance.md, "Scaling with model
# size (issue #20)"): python3 bench/scaling_models.py SHAPE N > m.toml, SHAPE one of
# star (N series R-C branches on a 0-junction), ladder (RC ladder), sum (a parameter that
# is a sum of N constants), outputs (N outputs), chain (mass-spring chain of N cells, 4N
# elements), par (N C and N R directly on one 0-junction: N - 1 C in derivative
# causality), sumout (an output summing N terms), sumsig (a signal summing N terms),
# hub (the star fed through a resistor: one algebraic loop through every branch R),
# bridge (N resistors in parallel between two 0-junctions, fed through a resistor, a
# capacitor on the far side: one loop through every R), ring (a ring of N 0-junctions,
# each with a resistor to ground, joined by resistors, fed by a flow source into a
# capacitor on the first: one loop of N - 1 efforts, a sparse cyclic system).
import sys
shape, n = sys.argv[1], int(sys.argv[2])
L = []
if shape == "star":  # 0-junction with n R-C branches (each a 1-junction)
    L += ['[model]','name="star"','[parameters]','R="1 Ohm"','C="1 F"','[elements]','J={type="0"}','S={type="MSe",effort="1"}']
    for k in range(n):
        L.append(f'J{k}={{type="1"}}'); L.append(f'R{k}={{type="R",R="R"}}'); L.append(f'C{k}={{type="C",C="C",q0="0"}}')
    L.append('[bonds]'); L.append('s="S -> J"')
    for k in range(n):
        L.append(f'a{k}="J -> J{k}"'); L.append(f'b{k}="J{k} -> R{k}"'); L.append(f'c{k}="J{k} -> C{k}"')
    L += ['[outputs]','q="C0.q"']
elif shape == "ladder":  # RC ladder: 0(C) - 1(R) - 0(C) ...
    L += ['[model]','name="ladder"','[parameters]','R="1 Ohm"','C="1 F"','[elements]','S={type="MSe",effort="1"}','J1_0={type="1"}','R_0={type="R",R="R"}']
    for k in range(n):
        L.append(f'J0_{k}={{type="0"}}'); L.append(f'C_{k}={{type="C",C="C",q0="0"}}')
        L.append(f'J1_{k+1}={{type="1"}}'); L.append(f'R_{k+1}={{type="R",R="R"}}')
    L.append('[bonds]'); L.append('s="S -> J1_0"'); L.append('r0="J1_0 -> R_0"')
    for k in range(n):
        L.append(f'a{k}="J1_{k} -> J0_{k}"'); L.append(f'c{k}="J0_{k} -> C_{k}"')
        L.append(f'b{k}="J0_{k} -> J1_{k+1}"'); L.append(f'r{k+1}="J1_{k+1} -> R_{k+1}"')
    L += ['[outputs]','q="C_0.q"']
elif shape == "sum":
    L += ['[model]','name="sum"','[parameters]','R="1 Ohm"','C="1 F"','k="' + ' + '.join(['1']*n) + '"','[elements]','J={type="0"}','C1={type="C",C="C",q0="k"}','R1={type="R",R="R"}','[bonds]','b1="J -> C1"','b2="J -> R1"','[outputs]','q="C1.q"']
elif shape == "outputs":
    L += ['[model]','name="outs"','[parameters]','R="1 Ohm"','C="1 F"','[elements]','J={type="0"}','C1={type="C",C="C",q0="1"}','R1={type="R",R="R"}','[bonds]','b1="J -> C1"','b2="J -> R1"','[outputs]']
    for k in range(n): L.append(f'o{k}="C1.q"')
elif shape == "chain":  # mass-spring chain: 1(I) - 0(C) alternating, with R
    L += ['[model]','name="chain"','[parameters]','m="1 kg"','c="1 m/N"','[elements]']
    for k in range(n):
        L.append(f'P{k}={{type="1"}}'); L.append(f'I{k}={{type="I",I="m",p0="0"}}')
        L.append(f'Z{k}={{type="0"}}'); L.append(f'K{k}={{type="C",C="c",q0="0"}}')
    L.append('[bonds]')
    for k in range(n):
        L.append(f'i{k}="P{k} -> I{k}"'); L.append(f'a{k}="P{k} -> Z{k}"'); L.append(f'k{k}="Z{k} -> K{k}"')
        if k+1<n: L.append(f'n{k}="Z{k} -> P{k+1}"')
    L += ['[outputs]','x="K0.q"']
elif shape == "hub":  # the star fed through an R: Se - 1(RS) - 0 - n x 1(R, C)
    L += ['[model]','name="hub"','[parameters]','R="1 Ohm"','C="1 F"','[elements]','J={type="0"}','S={type="Se",effort="1"}','JS={type="1"}','RS={type="R",R="R"}']
    for k in range(n):
        L.append(f'J{k}={{type="1"}}'); L.append(f'R{k}={{type="R",R="R"}}'); L.append(f'C{k}={{type="C",C="C",q0="0"}}')
    L += ['[bonds]','s="S -> JS"','r="JS -> RS"','h="JS -> J"']
    for k in range(n):
        L.append(f'a{k}="J -> J{k}"'); L.append(f'b{k}="J{k} -> R{k}"'); L.append(f'c{k}="J{k} -> C{k}"')
    L += ['[outputs]','q="C0.q"']
elif shape == "bridge":  # Se - 1(RS) - 0a - n x 1(R) - 0b - C
    L += ['[model]','name="bridge"','[parameters]','R="1 Ohm"','C="1 F"','[elements]','S={type="Se",effort="1"}','JS={type="1"}','RS={type="R",R="R"}','A={type="0"}','B={type="0"}','CL={type="C",C="C",q0="0"}']
    for k in range(n):
        L.append(f'J{k}={{type="1"}}'); L.append(f'R{k}={{type="R",R="R"}}')
    L += ['[bonds]','s="S -> JS"','r="JS -> RS"','h="JS -> A"','l="B -> CL"']
    for k in range(n):
        L.append(f'a{k}="A -> J{k}"'); L.append(f'b{k}="J{k} -> R{k}"'); L.append(f'c{k}="J{k} -> B"')
    L += ['[outputs]','q="CL.q"']
elif shape == "ring":  # Sf into 0_0 (with C); 0_k - 1(R) - 0_k+1 around a ring, R to ground on each 0_k
    L += ['[model]','name="ring"','[parameters]','R="1 Ohm"','C="1 F"','[elements]','F={type="Sf",flow="1"}','CL={type="C",C="C",q0="0"}']
    for k in range(n):
        L.append(f'Z{k}={{type="0"}}'); L.append(f'G{k}={{type="R",R="R"}}'); L.append(f'J{k}={{type="1"}}'); L.append(f'R{k}={{type="R",R="R"}}')
    L += ['[bonds]','f="F -> Z0"','l="Z0 -> CL"']
    for k in range(n):
        L.append(f'g{k}="Z{k} -> G{k}"'); L.append(f'a{k}="Z{k} -> J{k}"'); L.append(f'r{k}="J{k} -> R{k}"'); L.append(f'b{k}="J{k} -> Z{(k+1)%n}"')
    L += ['[outputs]','q="CL.q"']
if shape not in ("par","sumout","sumsig"): print("\n".join(L))
if shape == "par":  # 0-junction with n C and n R directly on it (n-1 C in derivative causality)
    L += ['[model]','name="par"','[parameters]','R="1 Ohm"','C="1 F"','[elements]','J={type="0"}']
    for k in range(n):
        L.append(f'R{k}={{type="R",R="R"}}'); L.append(f'C{k}={{type="C",C="C",q0="1"}}')
    L.append('[bonds]')
    for k in range(n):
        L.append(f'b{k}="J -> R{k}"'); L.append(f'c{k}="J -> C{k}"')
    L += ['[outputs]','q="C0.q"']
    print("\n".join(L))
if shape == "sumout":
    L += ['[model]','name="sumout"','[parameters]','R="1 Ohm"','C="1 F"','[elements]','J={type="0"}','C1={type="C",C="C",q0="1"}','R1={type="R",R="R"}','[bonds]','b1="J -> C1"','b2="J -> R1"','[outputs]','q="' + ' + '.join(['C1.q']*n) + '"']
    print("\n".join(L))
if shape == "sumsig":
    L += ['[model]','name="sumsig"','[parameters]','R="1 Ohm"','C="1 F"','[signals]','s={type="expression",expr="' + ' + '.join([f'{k%7+1}*t' for k in range(n)]) + '"}','[elements]','J={type="0"}','F={type="MSf",flow="s"}','C1={type="C",C="C",q0="1"}','R1={type="R",R="R"}','[bonds]','b0="F -> J"','b1="J -> C1"','b2="J -> R1"','[outputs]','q="C1.q"']
    print("\n".join(L))
