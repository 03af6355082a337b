% ddl.lp -- a meta-encoding of Defeasible Deontic Logic (docs/semantics.md).
%
% The theory arrives as facts written by ddlc/reason/asp.py, which also computes in Python
% what is static: the rule classes, opposition, attack and superiority relations, and which
% literals can be proved at all.  Literal 2a is atom a, 2a+1 its complement.
%   rsd(R,L)  R is a strict or defeasible rule without a mode for L;  rs(R,L) the strict ones;
%   rf(R,L)   a defeater without a mode for L
%   mh(R,I,L) the I-th head element of a rule with a mode (I > 1 only in an [O] chain), its
%             defeaters included;  ro(R,I,L) / rp(R,L)  the [O] / [P] rules among them that
%             are not defeaters;  chain(R,I,C,N)  R has an element after C = head I, N = ~C
%   bl/bo/bp/bno/bnp(R,L)  R has the body element L / [O]L / [P]L / ~[O]L / ~[P]L
%   att(S,L)  S (no mode) concludes an opponent of L, L has a rule in rsd, and one of those
%             is superior to S: bt(T,S,L), T > S (given under team defeat);  att0(S,L)
%             likewise where none is
%   oppD(L,M) M opposes L and M can be +D;  atk1(L) / atk(L)  L has an att, att0 or oppD,
%             and one / more rules in rsd;  ba(S,R,L)  (propagation) S attacks L, S > R in rsd
%   sup(S,W)  S > W (where read: rules with a mode, or no team defeat)
%   atto(S,J,L) / attp(S,J,L)  the attackers of [O]L / [P]L (at index J)
%   dp(L)     L can be +D (a theory fact, an open input, or a strict rule for it)
%   dlit(L)   a literal whose [O]/[P] tags are computed here (a modal head or a modal body)
%   tfact(L)  a theory fact;  open(L)  an input with #external in(L)
%   asp.py adds the tags of every literal nothing here computes (-D where no strict rule,
%   fact or input can prove it, -d where no rule either, -d [O] and -d [P] where no rule
%   with a mode concludes it and no body reads it) without grounding them.
%
% Every tag is the least fixpoint of monotone conditions: the -tags are proofs of
% non-provability built positively (a rule is discarded when a body element is refuted, never
% "not applicable"), so the program is stratified, has exactly one answer set, and a literal
% in a loop gets neither tag.  The only default negation is on facts and static relations,
% and in the well-founded part on the closure.
%
% The program is specialised by asp.py (docs in its module docstring): a part `x` comes with
% `x_strict` / `x_nostrict` / `x_modal` / `x_defeater` where the theory has (or lacks) strict
% rules, rules or bodies with a mode, defeaters.  It replaces live(S)/dead(S) (an attacker
% without a mode is alive / out) and liveI(S,J)/deadI(S,J) (a modal attacker at index J) by the
% option's predicates: applicable / discarded under ambiguity blocking, supported /
% unsupported under propagation (and, in the well-founded part, nlive/nliveI by napp/nappI or
% nsupp/nsupI: not live once the unfounded set is read as refuted); and body_ok(R) (body proved), body_okD(R) (proved for +D),
% body_okS(R) (supported), body_ep(R) / body_epD(R) (possible) by the conjunction over the
% body predicates the theory has (bl, and bo/bp/bno/bnp where some body has a mode).
%
% Tags: pD/mD  +D/-D,  pd/md  +d/-d,  pO/mO  +d/-d [O],  pP/mP  +d/-d [P],  pS/mS  +/- support.
% The rule behind a + tag is found by asp.py from the final tags (win* under no team defeat).

#program step.
% --- facts ------------------------------------------------------------------------------------
fact(L) :- tfact(L).
fact(L) :- in(L).
pD(L) :- fact(L).
pd(L) :- pD(L).
% -D of a literal nothing can make +D, where something reads it
mD(L) :- rsd(_,L), not dp(L).
mD(L) :- bl(_,L), not dp(L).

% --- rules: applicable and discarded --------------------------------------------------------------
app(R) :- rsd(R,_), body_ok(R).
disc(R) :- bl(R,L), md(L).

#program step_nostrict.
mD(L) :- dp(L), not fact(L).

#program step_strict.
% --- definite layer: +D / -D (a modal element of a strict rule counts by its modal tag) ---------
pD(L) :- rs(R,L), appD(R).
appD(R) :- rs(R,_), body_okD(R).
mD(L) :- dp(L), not fact(L), discD(R) : rs(R,L).
discD(R) :- rs(R,_), bl(R,L), mD(L).

#program step_strict_modal.
discD(R) :- rs(R,_), bo(R,L), mO(L).
discD(R) :- rs(R,_), bp(R,L), mP(L).
discD(R) :- rs(R,_), bno(R,L), pO(L).
discD(R) :- rs(R,_), bnp(R,L), pP(L).

#program step_defeater.
app(R) :- rf(R,_), body_ok(R).

#program step_modal.
mD(N) :- chain(_,_,_,N), not dp(N).
app(R) :- mh(R,1,_), body_ok(R).
disc(R) :- bo(R,L), mO(L).
disc(R) :- bp(R,L), mP(L).
disc(R) :- bno(R,L), pO(L).
disc(R) :- bnp(R,L), pP(L).
% Applicable at index I of a chain: body applicable and every earlier element in force and
% violated; discarded at I: body discarded or an earlier element not in force or not violated.
appI(R,1) :- mh(R,1,_), app(R).
appI(R,I+1) :- appI(R,I), chain(R,I,C,N), pO(C), pd(N).
discI(R,1) :- mh(R,1,_), disc(R).
discI(R,I+1) :- discI(R,I), chain(R,I,_,_).
discI(R,I+1) :- chain(R,I,C,_), mO(C).
discI(R,I+1) :- chain(R,I,_,N), md(N).

#program propagation.
% Ambiguity propagation: an attacker is out only when its body is unsupported, live when its
% body is supported.  Support (Antoniou et al., TOCL 2001), in every layer:
%   +S q: +D q, or some r in R_sd[q] is supported and every attacker s > r is discarded;
%   -S q: -D q, and every r in R_sd[q] is unsupported or has an applicable attacker s > r.
% [O] and [P] alike (pSO/mSO, pSP/mSP; +SO q gives +SP q, -SP q needs -SO q).  A rule is
% supported (at index I) when its plain and positive modal body elements (and, in a chain,
% [O]c_j and ~c_j for j < I) are +S; a negated modal element ~[O]a counts as proved/refuted.
supp(R) :- rsd(R,_), body_okS(R).
usupp(R) :- bl(R,L), mS(L).
pS(L) :- pD(L).
pS(L) :- rsd(R,L), supp(R), disc(S) : ba(S,R,L).
mS(L) :- mD(L), lostS(R,L) : rsd(R,L).
lostS(R,L) :- rsd(R,L), usupp(R).
lostS(R,L) :- ba(S,R,L), app(S).

#program propagation_defeater.
supp(R) :- rf(R,_), body_okS(R).

#program propagation_modal.
supp(R) :- mh(R,1,_), body_okS(R).
usupp(R) :- bo(R,L), mSO(L).
usupp(R) :- bp(R,L), mSP(L).
usupp(R) :- bno(R,L), pO(L).
usupp(R) :- bnp(R,L), pP(L).
supI(R,1)   :- mh(R,1,_), supp(R).
supI(R,I+1) :- supI(R,I), chain(R,I,C,N), pSO(C), pS(N).
usupI(R,1)   :- mh(R,1,_), usupp(R).
usupI(R,I+1) :- usupI(R,I), chain(R,I,_,_).
usupI(R,I+1) :- chain(R,I,C,_), mSO(C).
usupI(R,I+1) :- chain(R,I,_,N), mS(N).

pSO(Q) :- ro(R,I,Q), supI(R,I), discI(S,J) : sup(S,R), atto(S,J,Q).
mSO(Q) :- dlit(Q), lostSO(R,I,Q) : ro(R,I,Q).
lostSO(R,I,Q) :- ro(R,I,Q), usupI(R,I).
lostSO(R,I,Q) :- ro(R,I,Q), atto(S,J,Q), sup(S,R), appI(S,J).

pSP(Q) :- pSO(Q).
pSP(Q) :- rp(R,Q), supp(R), discI(S,J) : sup(S,R), attp(S,J,Q).
mSP(Q) :- mSO(Q), lostSP(R,Q) : rp(R,Q).
lostSP(R,Q) :- rp(R,Q), usupp(R).
lostSP(R,Q) :- rp(R,Q), attp(S,J,Q), sup(S,R), appI(S,J).

#program team.
% Factual layer with team defeat.  A literal without attackers and without an opponent that
% can be +D needs only an applicable rule; otherwise the attack conjunction is grounded once
% per literal (with several supporters, they are factored out: supd).  An attacker no rule
% for the literal is superior to is beaten only by being out (att0).
pd(L) :- rsd(R,L), app(R), not atk(L), not atk1(L).
pd(L) :- atk1(L), rsd(R,L), app(R), mD(M) : oppD(L,M); dead(S) : att0(S,L); beat(S,L) : att(S,L).
pd(L) :- atk(L), supd(L), mD(M) : oppD(L,M); dead(S) : att0(S,L); beat(S,L) : att(S,L).
supd(L) :- atk(L), rsd(R,L), app(R).
beat(S,L) :- att(S,L), dead(S).
beat(S,L) :- bt(T,S,L), app(T).
md(L) :- mD(L), disc(R) : rsd(R,L).
md(L) :- mD(L), oppD(L,M), pD(M).
md(L) :- mD(L), att0(S,L), live(S).
md(L) :- mD(L), att(S,L), live(S), disc(T) : bt(T,S,L).

#program team_modal.
% Deontic layer with team defeat.
pO(Q) :- supO(Q), beatO(S,J,Q) : atto(S,J,Q).
supO(Q) :- ro(R,I,Q), appI(R,I).
beatO(S,J,Q) :- atto(S,J,Q), deadI(S,J).
beatO(S,J,Q) :- atto(S,J,Q), sup(T,S), ro(T,I,Q), appI(T,I).
mO(Q) :- dlit(Q), discI(R,I) : ro(R,I,Q).
mO(Q) :- atto(S,J,Q), liveI(S,J), discI(T,I) : sup(T,S), ro(T,I,Q).

pP(Q) :- pO(Q).
pP(Q) :- supP(Q), beatP(S,J,Q) : attp(S,J,Q).
supP(Q) :- rp(R,Q), app(R).
beatP(S,J,Q) :- attp(S,J,Q), deadI(S,J).
beatP(S,J,Q) :- attp(S,J,Q), sup(T,S), rp(T,Q), app(T).
beatP(S,J,Q) :- attp(S,J,Q), sup(T,S), ro(T,I,Q), appI(T,I).
mP(Q) :- mO(Q), disc(R) : rp(R,Q).
mP(Q) :- mO(Q), attp(S,J,Q), liveI(S,J),
         disc(T) : sup(T,S), rp(T,Q); discI(T,I) : sup(T,S), ro(T,I,Q).

#program noteam.
% Factual layer without team defeat: one applicable rule must beat every live attacker.  The
% attackers no rule beats (att0) are joined once per literal (dead0 / live0), not per rule.
% The attackers some rule beats (att) are the leaves of a segment tree per literal (sleaf,
% sch, from asp.py); scover(R,L,K): the nodes covering those R does not beat, so a rule's
% condition grounds per covering node, not per attacker (linear up to a log factor).
pd(L) :- win(R,L).
win(R,L) :- rsd(R,L), app(R), dead0(L), mD(M) : oppD(L,M); sdead(L,K) : scover(R,L,K).
dead0(L) :- rsd(_,L), dead(S) : att0(S,L).
live0(L) :- att0(S,L), live(S).
sdead(L,K) :- sleaf(L,K,S), dead(S).
sdead(L,K) :- sch(L,K,_), sdead(L,C) : sch(L,K,C).
slive(L,K) :- sleaf(L,K,S), live(S).
slive(L,K) :- sch(L,K,C), slive(L,C).
md(L) :- mD(L), oppD(L,M), pD(M).
md(L) :- mD(L), lose(R,L) : rsd(R,L).
lose(R,L) :- rsd(R,L), disc(R).
lose(R,L) :- rsd(R,L), live0(L).
lose(R,L) :- scover(R,L,K), slive(L,K).

#program noteam_modal.
% Deontic layer without team defeat.  The attackers of [O]Q / [P]Q are the leaves of a segment
% tree per literal (oleaf/och, pleaf/pch, from asp.py), ocover/pcover the nodes covering the
% attackers a rule does not beat (as in the factual layer).
pO(Q) :- winO(R,Q).
winO(R,Q) :- ro(R,I,Q), appI(R,I), odead(Q,K) : ocover(R,Q,K).
mO(Q) :- dlit(Q), loseO(R,I,Q) : ro(R,I,Q).
loseO(R,I,Q) :- ro(R,I,Q), discI(R,I).
loseO(R,I,Q) :- olose(R,Q), ro(R,I,Q).
% (joined through olose: olive is recursive with loseO, and each new olive(Q,K) joined with
% ro(R,I,Q) first would meet every rule for Q -- quadratic in the rules for one literal)
olose(R,Q) :- ocover(R,Q,K), olive(Q,K).
odead(Q,K) :- oleaf(Q,K,S,J), deadI(S,J).
odead(Q,K) :- och(Q,K,_), odead(Q,C) : och(Q,K,C).
olive(Q,K) :- oleaf(Q,K,S,J), liveI(S,J).
olive(Q,K) :- och(Q,K,C), olive(Q,C).

pP(Q) :- pO(Q).
pP(Q) :- winP(R,Q).
winP(R,Q) :- rp(R,Q), app(R), pdead(Q,K) : pcover(R,Q,K).
mP(Q) :- mO(Q), loseP(R,Q) : rp(R,Q).
loseP(R,Q) :- rp(R,Q), disc(R).
loseP(R,Q) :- pcover(R,Q,K), plive(Q,K).
pdead(Q,K) :- pleaf(Q,K,S,J), deadI(S,J).
pdead(Q,K) :- pch(Q,K,_), pdead(Q,C) : pch(Q,K,C).
plive(Q,K) :- pleaf(Q,K,S,J), liveI(S,J).
plive(Q,K) :- pch(Q,K,C), plive(Q,C).

#program wf.
% Well-founded option.  A set U of literals (per tag) is unfounded when each meets its
% -condition once every member of U reads as refuted; the greatest one is asserted as wn(T,L)
% and the program solved again until no new literal is unfounded (the alternating fixpoint of
% well-founded defeasible logic).  Its complement, poss*, is the least fixpoint of the duals of
% the -conditions, with a -tag read as "not possible" and a +tag from the closure above.  Only
% literals that can be proved at all are candidates (the others have their - tags already).
% An attacker is live under U when its positive elements are proved and its negated modal ones
% (~[O]a, ~[P]a) are refuted or unfounded; nlive(S) / nliveI(S,J): it is not (a body element
% not proved, or a negated modal one proved or possible), which is monotone in poss*.
#external wn(dD,L) : dp(L).
#external wn(d,L) : dp(L).
#external wn(d,L) : rsd(_,L).
mD(L) :- wn(dD,L).
md(L) :- wn(d,L).
possD(L) :- fact(L).
epall(R) :- rsd(R,_), body_ep(R).
possd(L) :- possD(L).
unf(dD,L) :- dp(L), not possD(L), not mD(L).
unf(d,L)  :- dp(L), not possd(L), not md(L).
unf(d,L)  :- rsd(_,L), not possd(L), not md(L).
napp(S) :- bl(S,L), not pd(L).

#program wf_strict.
possD(L) :- rs(R,L), epD(R).
epD(R) :- rs(R,_), body_epD(R).

#program wf_modal.
#external wn(o,L) : dlit(L).
#external wn(p,L) : dlit(L).
mO(L) :- wn(o,L).
mP(L) :- wn(p,L).
epall(R) :- mh(R,1,_), body_ep(R).
possI(R,1)   :- mh(R,1,_), epall(R).
possI(R,I+1) :- possI(R,I), chain(R,I,C,N), possO(C), possd(N).
possP(Q) :- possO(Q).
unf(o,L)  :- dlit(L), not possO(L), not mO(L).
unf(p,L)  :- dlit(L), not possP(L), not mP(L).
napp(S) :- bo(S,L), not pO(L).
napp(S) :- bp(S,L), not pP(L).
napp(S) :- bno(S,L), pO(L).
napp(S) :- bno(S,L), possO(L).
napp(S) :- bnp(S,L), pP(L).
napp(S) :- bnp(S,L), possP(L).
nappI(S,1)   :- mh(S,1,_), napp(S).
nappI(S,I+1) :- nappI(S,I), chain(S,I,_,_).
nappI(S,I+1) :- chain(S,I,C,_), not pO(C).
nappI(S,I+1) :- chain(S,I,_,N), not pd(N).

#program wf_propagation.
% Support loops: +S q needs a supported rule whose superior attackers are out; the support
% tags are refuted like the others (wn(s,L), and wn(so,L) / wn(sp,L) for [O] and [P]).
#external wn(s,L) : dp(L).
#external wn(s,L) : rsd(_,L).
mS(L) :- wn(s,L).
possS(L) :- possD(L).
epS(R) :- rsd(R,_), body_epS(R).
possS(L) :- rsd(R,L), epS(R), napp(S) : ba(S,R,L).
unf(s,L) :- dp(L), not possS(L), not mS(L).
unf(s,L) :- rsd(_,L), not possS(L), not mS(L).
nsupp(S) :- bl(S,L), not pS(L).

#program wf_propagation_modal.
#external wn(so,L) : dlit(L).
#external wn(sp,L) : dlit(L).
mSO(L) :- wn(so,L).
mSP(L) :- wn(sp,L).
epS(R) :- mh(R,1,_), body_epS(R).
possSI(R,1)   :- mh(R,1,_), epS(R).
possSI(R,I+1) :- possSI(R,I), chain(R,I,C,N), possSO(C), possS(N).
possSO(Q) :- ro(R,I,Q), possSI(R,I), nappI(S,J) : sup(S,R), atto(S,J,Q).
possSP(Q) :- possSO(Q).
possSP(Q) :- rp(R,Q), epS(R), nappI(S,J) : sup(S,R), attp(S,J,Q).
unf(so,L) :- dlit(L), not possSO(L), not mSO(L).
unf(sp,L) :- dlit(L), not possSP(L), not mSP(L).
nsupp(S) :- bo(S,L), not pSO(L).
nsupp(S) :- bp(S,L), not pSP(L).
nsupp(S) :- bno(S,L), pO(L).
nsupp(S) :- bno(S,L), possO(L).
nsupp(S) :- bnp(S,L), pP(L).
nsupp(S) :- bnp(S,L), possP(L).
nsupI(S,1)   :- mh(S,1,_), nsupp(S).
nsupI(S,I+1) :- nsupI(S,I), chain(S,I,_,_).
nsupI(S,I+1) :- chain(S,I,C,_), not pSO(C).
nsupI(S,I+1) :- chain(S,I,_,N), not pS(N).

#program wf_team.
possd(L) :- possup(L), not pD(M) : oppD(L,M); nlive(S) : att0(S,L); okd(S,L) : att(S,L).
possup(L) :- rsd(R,L), epall(R).
okd(S,L) :- att(S,L), nlive(S).
okd(S,L) :- bt(T,S,L), epall(T).

#program wf_team_modal.
possO(Q) :- possupO(Q), okO(S,J,Q) : atto(S,J,Q).
possupO(Q) :- ro(R,I,Q), possI(R,I).
okO(S,J,Q) :- atto(S,J,Q), nliveI(S,J).
okO(S,J,Q) :- atto(S,J,Q), sup(T,S), ro(T,I,Q), possI(T,I).
possP(Q) :- possupP(Q), okP(S,J,Q) : attp(S,J,Q).
possupP(Q) :- rp(R,Q), epall(R).
okP(S,J,Q) :- attp(S,J,Q), nliveI(S,J).
okP(S,J,Q) :- attp(S,J,Q), sup(T,S), rp(T,Q), epall(T).
okP(S,J,Q) :- attp(S,J,Q), sup(T,S), ro(T,I,Q), possI(T,I).

#program wf_noteam.
possd(L) :- rsd(R,L), epall(R), nlive0(L), not pD(M) : oppD(L,M); snlive(L,K) : scover(R,L,K).
nlive0(L) :- rsd(_,L), nlive(S) : att0(S,L).
snlive(L,K) :- sleaf(L,K,S), nlive(S).
snlive(L,K) :- sch(L,K,_), snlive(L,C) : sch(L,K,C).

#program wf_noteam_modal.
possO(Q) :- ro(R,I,Q), possI(R,I), onlive(Q,K) : ocover(R,Q,K).
possP(Q) :- rp(R,Q), epall(R), pnlive(Q,K) : pcover(R,Q,K).
onlive(Q,K) :- oleaf(Q,K,S,J), nliveI(S,J).
onlive(Q,K) :- och(Q,K,_), onlive(Q,C) : och(Q,K,C).
pnlive(Q,K) :- pleaf(Q,K,S,J), nliveI(S,J).
pnlive(Q,K) :- pch(Q,K,_), pnlive(Q,C) : pch(Q,K,C).
