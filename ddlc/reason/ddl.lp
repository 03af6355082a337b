% ddl.lp -- a meta-encoding of Defeasible Deontic Logic (ddl-semantics.md, section 2).
%
% The theory arrives as facts (written by ddlc/reason/asp.py, one text per amendment):
%   lit(L)            every literal; literal 2a is atom a, 2a+1 its complement
%   dlit(L)           a literal whose [O]/[P] tags are computed here: a head of an O- or
%                     P-rule, or in a modal body element; every other literal is -d [O]
%                     and -d [P] (no rule for it), which asp.py adds without grounding
%   rule(R,K,M)       K in {s,d,f} (strict, defeasible, defeater), M in {n,o,p} (no mode, O, P)
%   head(R,I,L)       the I-th element of R's head (I > 1 only in a compensation chain)
%   body(R,E)         R has body element E;  elem(E,T,L) with T in {l,o,p,no,np}:
%                     l = plain L, o = [O]L, p = [P]L, no = ~[O]L, np = ~[P]L
%   sup(S,W)          S > W;   conflict(L,M)   declared conflict;   tfact(L)   theory fact
%   #external in(L)   an input fact of one decision (only open literals: asp.py);   #external wn(T,L)   (well-founded loop)
%
% The proof conditions are parts parameterised by k (asp.py always grounds k = 0).  Every tag is computed
% as the least fixpoint of monotone conditions: the -tags are proofs of non-provability built
% positively (a rule is discarded when a body element is refuted, never "not applicable"), so
% the program is stratified, has exactly one answer set, and a literal in a loop gets neither
% tag.  The only default negation is on facts and, in the well-founded part, on the closure.
%
% Tags: pD/mD  +D/-D,  pd/md  +d/-d,  pO/mO  +d/-d [O],  pP/mP  +d/-d [P],  pS/mS  +/- support.

#program step(k).
act(k).

% Grounding: ddlc/reason/asp.py adds every part with k replaced by the step number (a plain
% program, not a parameterised one: gringo grounds the recursive components of a parameterised
% part far more slowly, superlinearly on chain-strict and mix).

% --- static relations of the whole (amended) theory: facts at grounding time -----------------
cmp(k,L,L+1) :- lit(L), L \ 2 = 0.
cmp(k,L,L-1) :- lit(L), L \ 2 = 1.
opp(k,L,M) :- cmp(k,L,M).
opp(k,L,M) :- conflict(L,M).
opp(k,L,M) :- conflict(M,L).
rs(k,R,L)  :- rule(R,s,n), head(R,1,L).                        % R_s[L]
rsd(k,R,L) :- rule(R,K,n), head(R,1,L), K != f.                % R_sd[L]
att(k,S,L) :- rule(S,_,n), head(S,1,M), opp(k,L,M).            % R[m], m opposing L
ro(k,R,I,L) :- rule(R,K,o), head(R,I,L), K != f.               % O-rules for L at index I
rp(k,R,L)   :- rule(R,K,p), head(R,1,L), K != f.               % P-rules for L
atto(k,S,J,L) :- rule(S,_,o), head(S,J,M), opp(k,L,M).         % attackers of [O]L
atto(k,S,1,L) :- rule(S,_,p), head(S,1,M), opp(k,L,M).
attp(k,S,J,L) :- rule(S,_,o), head(S,J,M), opp(k,L,M).         % attackers of [P]L

% --- facts ----------------------------------------------------------------------------------
fact(k,L) :- act(k), tfact(L).
fact(k,L) :- act(k), in(L).

% --- definite layer: +D / -D ------------------------------------------------------------------
pD(k,L) :- fact(k,L).
pD(k,L) :- rs(k,R,L), act(k), okD(k,E) : body(R,E).
mD(k,L) :- nofact(k,L), discD(k,R) : rs(k,R,L).
nofact(k,L) :- lit(L), act(k), not fact(k,L).
okD(k,E) :- elem(E,l,L), pD(k,L).
koD(k,E) :- elem(E,l,L), mD(k,L).
okD(k,E) :- elem(E,T,_), T != l, ok(k,E).    % a modal element of a strict rule: its modal tag
koD(k,E) :- elem(E,T,_), T != l, ko(k,E).
discD(k,R) :- rs(k,R,_), body(R,E), koD(k,E).

% --- body elements: proved (ok) and refuted (ko) ------------------------------------------------
ok(k,E) :- elem(E,l,L),  pd(k,L).
ok(k,E) :- elem(E,o,L),  pO(k,L).
ok(k,E) :- elem(E,p,L),  pP(k,L).
ok(k,E) :- elem(E,no,L), mO(k,L).
ok(k,E) :- elem(E,np,L), mP(k,L).
ko(k,E) :- elem(E,l,L),  md(k,L).
ko(k,E) :- elem(E,o,L),  mO(k,L).
ko(k,E) :- elem(E,p,L),  mP(k,L).
ko(k,E) :- elem(E,no,L), pO(k,L).
ko(k,E) :- elem(E,np,L), pP(k,L).
app(k,R)  :- rule(R,_,_), act(k), ok(k,E) : body(R,E).         % applicable
disc(k,R) :- body(R,E), ko(k,E).                               % discarded

% --- applicable / discarded at index I of a compensation chain ---------------------------------
% Applicable at I: body applicable and every earlier element in force and violated.
appI(k,R,1)   :- app(k,R), head(R,1,_).
appI(k,R,I+1) :- appI(k,R,I), head(R,I,C), head(R,I+1,_), pO(k,C), cmp(k,C,N), pd(k,N).
discI(k,R,1)   :- disc(k,R), head(R,1,_).
discI(k,R,I+1) :- discI(k,R,I), head(R,I+1,_).
discI(k,R,I+1) :- head(R,I,C), head(R,I+1,_), mO(k,C).
discI(k,R,I+1) :- head(R,I,C), head(R,I+1,_), cmp(k,C,N), md(k,N).

% --- +d from +D, and the rule behind +D ------------------------------------------------------------
pd(k,L) :- pD(k,L).
why(k,dD,L,R) :- rs(k,R,L), act(k), not fact(k,L), okD(k,E) : body(R,E).

#program blocking(k).
% Ambiguity blocking: an attacker (at index J) is out when discarded, live when applicable.
adeadI(k,S,J) :- discI(k,S,J).
aliveI(k,S,J) :- appI(k,S,J).

#program propagation(k).
% Ambiguity propagation: an attacker is out only when its body is unsupported, live when its
% body is supported.  Support (Antoniou et al., TOCL 2001), in every layer:
%   +S q: +D q, or some r in R_sd[q] is supported and every attacker s > r is discarded;
%   -S q: -D q, and every r in R_sd[q] is unsupported or has an applicable attacker s > r.
% [O] and [P] alike (pSO/mSO, pSP/mSP; +SO q gives +SP q, -SP q needs -SO q).  A rule is
% supported (at index I) when its plain and positive modal body elements (and, in a chain,
% [O]c_j and ~c_j for j < I) are +S; a negated modal element ~[O]a counts as proved/refuted.
okS(k,E) :- elem(E,l,L), pS(k,L).
okS(k,E) :- elem(E,o,L), pSO(k,L).
okS(k,E) :- elem(E,p,L), pSP(k,L).
okS(k,E) :- elem(E,T,_), ok(k,E), T = (no;np).
koS(k,E) :- elem(E,l,L), mS(k,L).
koS(k,E) :- elem(E,o,L), mSO(k,L).
koS(k,E) :- elem(E,p,L), mSP(k,L).
koS(k,E) :- elem(E,T,_), ko(k,E), T = (no;np).
supI(k,R,1)   :- rule(R,_,_), head(R,1,_), act(k), okS(k,E) : body(R,E).
supI(k,R,I+1) :- supI(k,R,I), head(R,I,C), head(R,I+1,_), pSO(k,C), cmp(k,C,N), pS(k,N).
usupI(k,R,1)   :- body(R,E), koS(k,E), head(R,1,_).
usupI(k,R,I+1) :- usupI(k,R,I), head(R,I+1,_).
usupI(k,R,I+1) :- head(R,I,C), head(R,I+1,_), mSO(k,C).
usupI(k,R,I+1) :- head(R,I,C), head(R,I+1,_), cmp(k,C,N), mS(k,N).
adeadI(k,S,J) :- usupI(k,S,J).
aliveI(k,S,J) :- supI(k,S,J).

pS(k,L) :- pD(k,L).
pS(k,L) :- rsd(k,R,L), supI(k,R,1), disc(k,S) : sup(S,R), att(k,S,L).
mS(k,L) :- mD(k,L), lostS(k,R,L) : rsd(k,R,L).
lostS(k,R,L) :- rsd(k,R,L), usupI(k,R,1).
lostS(k,R,L) :- rsd(k,R,L), att(k,S,L), sup(S,R), app(k,S).

pSO(k,Q) :- ro(k,R,I,Q), supI(k,R,I), discI(k,S,J) : sup(S,R), atto(k,S,J,Q).
mSO(k,Q) :- dlit(Q), act(k), lostSO(k,R,I,Q) : ro(k,R,I,Q).
lostSO(k,R,I,Q) :- ro(k,R,I,Q), usupI(k,R,I).
lostSO(k,R,I,Q) :- ro(k,R,I,Q), atto(k,S,J,Q), sup(S,R), appI(k,S,J).

pSP(k,Q) :- pSO(k,Q).
pSP(k,Q) :- rp(k,R,Q), supI(k,R,1), discI(k,S,J) : sup(S,R), attp(k,S,J,Q).
mSP(k,Q) :- mSO(k,Q), lostSP(k,R,Q) : rp(k,R,Q).
lostSP(k,R,Q) :- rp(k,R,Q), usupI(k,R,1).
lostSP(k,R,Q) :- rp(k,R,Q), attp(k,S,J,Q), sup(S,R), appI(k,S,J).

#program team(k).
% Factual layer with team defeat.
% (the supporter is factored out: the attack conjunction is grounded once per literal)
pd(k,L) :- supd(k,L), mD(k,M) : opp(k,L,M); beat(k,S,L) : att(k,S,L).
supd(k,L) :- rsd(k,R,L), app(k,R).
beat(k,S,L) :- att(k,S,L), adeadI(k,S,1).
beat(k,S,L) :- att(k,S,L), sup(T,S), rsd(k,T,L), app(k,T).
md(k,L) :- mD(k,L), disc(k,R) : rsd(k,R,L).
md(k,L) :- mD(k,L), opp(k,L,M), pD(k,M).
md(k,L) :- mD(k,L), att(k,S,L), aliveI(k,S,1), disc(k,T) : sup(T,S), rsd(k,T,L).
why(k,d,L,R) :- rsd(k,R,L), app(k,R), pd(k,L), not pD(k,L).

% Deontic layer with team defeat.
pO(k,Q) :- supO(k,Q), beatO(k,S,J,Q) : atto(k,S,J,Q).
supO(k,Q) :- ro(k,R,I,Q), appI(k,R,I).
beatO(k,S,J,Q) :- atto(k,S,J,Q), adeadI(k,S,J).
beatO(k,S,J,Q) :- atto(k,S,J,Q), sup(T,S), ro(k,T,I,Q), appI(k,T,I).
mO(k,Q) :- dlit(Q), act(k), discI(k,R,I) : ro(k,R,I,Q).
mO(k,Q) :- atto(k,S,J,Q), aliveI(k,S,J), discI(k,T,I) : sup(T,S), ro(k,T,I,Q).
why(k,o,Q,R) :- ro(k,R,I,Q), appI(k,R,I), pO(k,Q).

pP(k,Q) :- pO(k,Q).
pP(k,Q) :- supP(k,Q), beatP(k,S,J,Q) : attp(k,S,J,Q).
supP(k,Q) :- rp(k,R,Q), app(k,R).
beatP(k,S,J,Q) :- attp(k,S,J,Q), adeadI(k,S,J).
beatP(k,S,J,Q) :- attp(k,S,J,Q), sup(T,S), rp(k,T,Q), app(k,T).
beatP(k,S,J,Q) :- attp(k,S,J,Q), sup(T,S), ro(k,T,I,Q), appI(k,T,I).
mP(k,Q) :- mO(k,Q), disc(k,R) : rp(k,R,Q).
mP(k,Q) :- mO(k,Q), attp(k,S,J,Q), aliveI(k,S,J),
           disc(k,T) : sup(T,S), rp(k,T,Q); discI(k,T,I) : sup(T,S), ro(k,T,I,Q).
why(k,p,Q,R) :- rp(k,R,Q), app(k,R), pP(k,Q), not pO(k,Q).

#program noteam(k).
% Factual layer without team defeat: one applicable rule must beat every live attacker.
pd(k,L) :- win(k,R,L).
win(k,R,L) :- rsd(k,R,L), app(k,R), mD(k,M) : opp(k,L,M); adeadI(k,S,1) : att(k,S,L), not sup(R,S).
md(k,L) :- mD(k,L), opp(k,L,M), pD(k,M).
md(k,L) :- mD(k,L), lose(k,R,L) : rsd(k,R,L).
lose(k,R,L) :- rsd(k,R,L), disc(k,R).
lose(k,R,L) :- rsd(k,R,L), att(k,S,L), aliveI(k,S,1), not sup(R,S).
why(k,d,L,R) :- win(k,R,L), not pD(k,L).

% Deontic layer without team defeat.
pO(k,Q) :- winO(k,R,Q).
winO(k,R,Q) :- ro(k,R,I,Q), appI(k,R,I), adeadI(k,S,J) : atto(k,S,J,Q), not sup(R,S).
mO(k,Q) :- dlit(Q), act(k), loseO(k,R,I,Q) : ro(k,R,I,Q).
loseO(k,R,I,Q) :- ro(k,R,I,Q), discI(k,R,I).
loseO(k,R,I,Q) :- ro(k,R,I,Q), atto(k,S,J,Q), aliveI(k,S,J), not sup(R,S).
why(k,o,Q,R) :- winO(k,R,Q).

pP(k,Q) :- pO(k,Q).
pP(k,Q) :- winP(k,R,Q).
winP(k,R,Q) :- rp(k,R,Q), app(k,R), adeadI(k,S,J) : attp(k,S,J,Q), not sup(R,S).
mP(k,Q) :- mO(k,Q), loseP(k,R,Q) : rp(k,R,Q).
loseP(k,R,Q) :- rp(k,R,Q), disc(k,R).
loseP(k,R,Q) :- rp(k,R,Q), attp(k,S,J,Q), aliveI(k,S,J), not sup(R,S).
why(k,p,Q,R) :- winP(k,R,Q), not pO(k,Q).

#program wf(k).
% Well-founded option.  poss* is the least fixpoint of the duals of the -conditions, reading a
% -tag as "not possible" and a +tag from the closure above; what is not possible is the
% greatest unfounded set.  The engine asserts those as wn(T,L) and solves again until no new
% literal is unfounded (the alternating fixpoint of well-founded defeasible logic).
mD(k,L) :- act(k), wn(dD,L).
md(k,L) :- act(k), wn(d,L).
mO(k,L) :- act(k), wn(o,L).
mP(k,L) :- act(k), wn(p,L).

possD(k,L) :- fact(k,L).
possD(k,L) :- rs(k,R,L), act(k), epD(k,E) : body(R,E).
epD(k,E) :- elem(E,l,L), possD(k,L).
epD(k,E) :- elem(E,T,_), T != l, ep(k,E).

ep(k,E) :- elem(E,l,L),  possd(k,L).
ep(k,E) :- elem(E,o,L),  possO(k,L).
ep(k,E) :- elem(E,p,L),  possP(k,L).
ep(k,E) :- elem(E,no,L), act(k), not pO(k,L).
ep(k,E) :- elem(E,np,L), act(k), not pP(k,L).
epall(k,R) :- rule(R,_,_), act(k), ep(k,E) : body(R,E).
possI(k,R,1)   :- epall(k,R), head(R,1,_).
possI(k,R,I+1) :- possI(k,R,I), head(R,I,C), head(R,I+1,_), possO(k,C), cmp(k,C,N), possd(k,N).

possd(k,L) :- possD(k,L).
possP(k,Q) :- possO(k,Q).

unf(k,dD,L) :- lit(L), act(k), not possD(k,L), not mD(k,L).
unf(k,d,L)  :- lit(L), act(k), not possd(k,L), not md(k,L).
unf(k,o,L)  :- dlit(L), act(k), not possO(k,L), not mO(k,L).
unf(k,p,L)  :- dlit(L), act(k), not possP(k,L), not mP(k,L).

#program wf_team(k).
possd(k,L) :- possup(k,L), not pD(k,M) : opp(k,L,M); okd(k,S,L) : att(k,S,L).
possup(k,L) :- rsd(k,R,L), epall(k,R).
okd(k,S,L) :- att(k,S,L), act(k), not aliveI(k,S,1).
okd(k,S,L) :- att(k,S,L), sup(T,S), rsd(k,T,L), epall(k,T).
possO(k,Q) :- possupO(k,Q), okO(k,S,J,Q) : atto(k,S,J,Q).
possupO(k,Q) :- ro(k,R,I,Q), possI(k,R,I).
okO(k,S,J,Q) :- atto(k,S,J,Q), act(k), not aliveI(k,S,J).
okO(k,S,J,Q) :- atto(k,S,J,Q), sup(T,S), ro(k,T,I,Q), possI(k,T,I).
possP(k,Q) :- possupP(k,Q), okP(k,S,J,Q) : attp(k,S,J,Q).
possupP(k,Q) :- rp(k,R,Q), epall(k,R).
okP(k,S,J,Q) :- attp(k,S,J,Q), act(k), not aliveI(k,S,J).
okP(k,S,J,Q) :- attp(k,S,J,Q), sup(T,S), rp(k,T,Q), epall(k,T).
okP(k,S,J,Q) :- attp(k,S,J,Q), sup(T,S), ro(k,T,I,Q), possI(k,T,I).

#program wf_noteam(k).
possd(k,L) :- rsd(k,R,L), epall(k,R), not pD(k,M) : opp(k,L,M); okd1(k,R,S,L) : att(k,S,L).
okd1(k,R,S,L) :- rsd(k,R,L), att(k,S,L), act(k), not aliveI(k,S,1).
okd1(k,R,S,L) :- rsd(k,R,L), att(k,S,L), sup(R,S).
possO(k,Q) :- ro(k,R,I,Q), possI(k,R,I), act(k), not aliveI(k,S,J) : atto(k,S,J,Q), not sup(R,S).
possP(k,Q) :- rp(k,R,Q), epall(k,R), act(k), not aliveI(k,S,J) : attp(k,S,J,Q), not sup(R,S).
