# Makes openWakeWord's feature models loadable by OpenCV 4.6's ONNX importer (which lacks Clip with
# input bounds and Max against a constant): each Max(x, c) with a constant c becomes Clip(x, min=c),
# the first Clip(x, 1e-10, inf) of the mel model Clip(x, min=1e-10); the mel model ends at the log
# (10 log10) and the caller clamps at its maximum - 80 dB, which used a dynamic bound.
import onnx, sys
from onnx import helper, numpy_helper
src, kind, dst = sys.argv[1], sys.argv[2], sys.argv[3]
m = onnx.load(src)
g = m.graph
inits = {i.name: numpy_helper.to_array(i) for i in g.initializer}
nodes = []
for n in g.node:
    if n.op_type == 'Max' and len(n.input) == 2 and n.input[1] in inits:
        nodes.append(helper.make_node('Clip', [n.input[0]], list(n.output), name=n.name, min=float(inits[n.input[1]].ravel()[0]), max=3.0e38))
    elif n.op_type == 'Clip' and len(n.input) == 3 and n.input[1] in inits:
        nodes.append(helper.make_node('Clip', [n.input[0]], list(n.output), name=n.name, min=float(inits[n.input[1]]), max=3.0e38))
    else:
        nodes.append(n)
if kind == 'mel':
    # keep the graph up to the 10 log10 (the Sub of 0 before ReduceMax); drop the top-db clamp
    keep = []
    for n in nodes:
        keep.append(n)
        if n.op_type == 'Sub' and 'ReduceMax' in n.output[0]:
            n.output[0] = 'output'; break
    nodes = keep
del g.node[:]
g.node.extend(nodes)
onnx.save(m, dst)
