#!/usr/bin/env python3
"""Scores a registration made from nicp_warp_case.py: mean and max distance of the registered
vertices to their true positions (% of the diagonal) and triangles whose normal flipped.
usage: nicp_score.py CASE_DIR [REGISTERED.obj]   (default CASE_DIR/out.obj)"""
import numpy as np, sys
d=sys.argv[1]
def read_obj(p):
    V=[];F=[]
    for l in open(p):
        if l.startswith('v '): V.append([float(x) for x in l.split()[1:4]])
        elif l.startswith('f '): F.append([int(x.split('/')[0])-1 for x in l.split()[1:4]])
    return np.array(V),np.array(F)
R,F = read_obj(sys.argv[2] if len(sys.argv)>2 else d+'/out.obj')
T = np.load(d+'/truth.npy')
diag=np.linalg.norm(T.max(0)-T.min(0))
err=np.linalg.norm(R-T,axis=1)
n=lambda V: np.cross(V[F[:,1]]-V[F[:,0]],V[F[:,2]]-V[F[:,0]])
flip=((n(R)*n(T)).sum(1)<=0).sum()
print("mean corr err %.3f%%  max %.2f%%  flipped %d / %d"%(100*err.mean()/diag,100*err.max()/diag,flip,len(F)))
