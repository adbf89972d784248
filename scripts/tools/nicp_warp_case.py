#!/usr/bin/env python3
"""Makes a registration case with known correspondences from a real mesh (or a height-field patch):
the template is the mesh itself; the target is its twice midpoint-subdivided surface under a smooth
non-rigid warp (two Gaussian bulges, a bend, anisotropic scale; AMP of the diagonal) and a random
rigid motion, written as a point cloud with normals (target.ply); truth.npy holds the warped
template vertices, landmarks.txt ten of them. Used for the NICP accuracy table in
docs/registration.md.

usage: nicp_warp_case.py MESH.off|hfN OUT_DIR [SEED] [AMP]     (hfN: an N x N height-field patch)
then:  morphage nicp --template OUT/template.obj --target OUT/target.ply --landmarks OUT/landmarks.txt --out OUT/out.obj
       nicp_score.py OUT
"""
import numpy as np, sys, os
rng = np.random.default_rng(int(sys.argv[3]) if len(sys.argv)>3 else 1)
def read_off(p):
    t = open(p).read().split()
    assert t[0]=='OFF'; nv,nf = int(t[1]),int(t[2]); k=4
    V = np.array(t[k:k+3*nv],float).reshape(nv,3); k+=3*nv
    F = np.array(t[k:k+4*nf],int).reshape(nf,4)[:,1:]
    return V,F
def heightfield(n):
    x,y = np.meshgrid(np.linspace(-1,1,n),np.linspace(-1,1,n))
    z = 0.3*np.exp(-(x**2+y**2)/0.3) + 0.05*np.sin(3*x)*np.cos(2*y)
    V = np.c_[x.ravel(),y.ravel(),z.ravel()]
    idx = np.arange(n*n).reshape(n,n)
    a=idx[:-1,:-1].ravel(); b=idx[:-1,1:].ravel(); c=idx[1:,:-1].ravel(); d=idx[1:,1:].ravel()
    F = np.r_[np.c_[a,b,d], np.c_[a,d,c]]
    return V,F
def subdiv(V,F):
    e = np.sort(np.r_[F[:,[0,1]],F[:,[1,2]],F[:,[2,0]]],axis=1)
    u,inv = np.unique(e,axis=0,return_inverse=True)
    inv = inv.ravel()
    m = len(F); nv=len(V)
    mids = (V[u[:,0]]+V[u[:,1]])/2
    ab,bc,ca = inv[:m]+nv, inv[m:2*m]+nv, inv[2*m:]+nv
    F2 = np.r_[np.c_[F[:,0],ab,ca],np.c_[F[:,1],bc,ab],np.c_[F[:,2],ca,bc],np.c_[ab,bc,ca]]
    return np.r_[V,mids],F2
def vnormals(V,F):
    fn = np.cross(V[F[:,1]]-V[F[:,0]],V[F[:,2]]-V[F[:,0]])
    N = np.zeros_like(V)
    for k in range(3): np.add.at(N,F[:,k],fn)
    return N/np.linalg.norm(N,axis=1,keepdims=True)
def warp(X,c,size,amp,R,t):
    p=(X-c)/size
    g1=np.exp(-((p-[0.2,0.15,0.3])**2).sum(1)/0.04); g2=np.exp(-((p-[-0.25,-0.2,0.2])**2).sum(1)/0.06)
    d=np.c_[0.6*np.sin(2*p[:,1])+0.5*g2, 0.4*p[:,0]**2-0.3*g1, 0.8*g1-0.6*g2+0.5*p[:,0]*p[:,1]]
    W = X + amp*size*d + np.c_[0.08*(X-c)[:,0], -0.05*(X-c)[:,1], 0*X[:,0]]
    return W@R.T + t
def write_ply(p,V,N):
    with open(p,'w') as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n"%len(V))
        np.savetxt(f,np.c_[V,N],fmt='%.7g')
def write_obj(p,V,F):
    with open(p,'w') as f:
        np.savetxt(f,V,fmt='v %.9g %.9g %.9g'); np.savetxt(f,F+1,fmt='f %d %d %d')
kind=sys.argv[1]; out=sys.argv[2]; os.makedirs(out,exist_ok=True)
if kind.startswith("hf"): V,F = heightfield(int(kind[2:]) if len(kind)>2 else 231)
else: V,F = read_off(kind)
diag = np.linalg.norm(V.max(0)-V.min(0)); c=V.mean(0)
ax = rng.normal(size=3); ax/=np.linalg.norm(ax); ang=0.4
K=np.array([[0,-ax[2],ax[1]],[ax[2],0,-ax[0]],[-ax[1],ax[0],0]]); R=np.eye(3)+np.sin(ang)*K+(1-np.cos(ang))*K@K
t = rng.normal(size=3)*diag*0.3
amp = float(sys.argv[4]) if len(sys.argv)>4 else 0.05
Vs,Fs = subdiv(V,F)
if len(Vs) < 120000: Vs,Fs = subdiv(Vs,Fs)
Wt = warp(Vs,c,diag,amp,R,t); Nt = vnormals(Wt,Fs)
truth = warp(V,c,diag,amp,R,t)
write_obj(out+'/template.obj',V,F)
write_ply(out+'/target.ply',Wt,Nt)
np.save(out+'/truth.npy',truth)
lm = rng.choice(len(V),10,replace=False)
with open(out+'/landmarks.txt','w') as f:
    for i in lm: f.write("%d %.9g %.9g %.9g\n"%(i,*truth[i]))
print(kind, len(V), 'target pts', len(Wt))
