"""Analytic tool acceleration check (cylindrical form of J qdd + Jdot qd), dense sampling."""
import numpy as np, cobotraj as ct, sys
sys.path.insert(0, __import__('os').path.dirname(__import__('os').path.abspath(__file__)))
from final import plan
from lib import A_, TOOL, AM, VM
def tool_acc(spl, s, rate):
    T=spl.t[-1]*s; u=np.arange(0,T,1/rate)/s
    q=spl(u); qd=spl(u,1)/s; qdd=spl(u,2)/s**2
    a2,a3,L4=A_[1],A_[2],A_[3]+TOOL
    p=np.cumsum(q[:,1:],1); pd=np.cumsum(qd[:,1:],1); pdd=np.cumsum(qdd[:,1:],1)
    f2,f3,f4=p.T; d2,d3,d4=pd.T; e2,e3,e4=pdd.T
    R=-a2*np.sin(f2)+a3*np.cos(f3)+L4*np.sin(f4)
    Rd=-a2*np.cos(f2)*d2-a3*np.sin(f3)*d3+L4*np.cos(f4)*d4
    Rdd=a2*np.sin(f2)*d2**2-a2*np.cos(f2)*e2-a3*np.cos(f3)*d3**2-a3*np.sin(f3)*e3-L4*np.sin(f4)*d4**2+L4*np.cos(f4)*e4
    Zd=-a2*np.sin(f2)*d2+a3*np.cos(f3)*d3+L4*np.sin(f4)*d4
    Zdd=-a2*np.cos(f2)*d2**2-a2*np.sin(f2)*e2-a3*np.sin(f3)*d3**2+a3*np.cos(f3)*e3+L4*np.cos(f4)*d4**2+L4*np.sin(f4)*e4
    w=qd[:,0]; wd=qdd[:,0]
    ar=Rdd-R*w**2; ath=R*wd+2*Rd*w
    v=np.sqrt(Rd**2+(R*w)**2+Zd**2)
    return np.sqrt(ar**2+ath**2+Zdd**2).max()/AM, v.max()/VM
P=ct.reference_path()
for name,kw in [('A',dict(c_corner=8.0)),('B',dict(c_corner=8.0,share=0.999,mu_c=0.995))]:
    pl,spl,s,nref,hist,t,v=plan(P,**kw)
    for rate in (1e4,1e5,1e6):
        print(name, 'rate %.0e analytic a/a_m=%.6f v/v_m=%.5f'%((rate,)+tool_acc(spl,s,rate)))
